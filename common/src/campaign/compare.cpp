// The comparison of two campaign.json texts: what a refused --resume or merge names.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <map>
#include <string>
#include <vector>

#include "internal.hpp"

namespace suspftc::campaign::detail {

// What differs between two campaign.json texts (this campaign's and a folder's), each as
// "what: this (here) against that (there)"; empty when they are the same campaign. Compared:
// the code version, every resolved key of the base scenario, and every field of the expanded
// spec (window, degradation, verdict settings, base.set, each axis).
std::vector<std::string> differences(const std::string& here_text, const std::string& there_text,
                                     const std::string& here_name, const std::string& there_name) {
  std::vector<std::string> out;
  YAML::Node here, there;
  try {
    here = YAML::Load(here_text);
    there = YAML::Load(there_text);
  } catch (const YAML::Exception& e) {
    return {fmt::format("its campaign.json is not valid JSON ({})", e.msg)};
  }
  const auto flow = [](const YAML::Node& n) {
    if (!n) return std::string("(none)");
    YAML::Emitter e;
    e.SetMapFormat(YAML::Flow);
    e.SetSeqFormat(YAML::Flow);
    e << n;
    return std::string(e.c_str());
  };
  const auto differ = [&](const std::string& what, const YAML::Node& a, const YAML::Node& b) {
    const std::string x = flow(a), y = flow(b);
    if (x != y)
      out.push_back(fmt::format("{}: {} in {}, {} in {}", what, x, here_name, y, there_name));
  };
  if (flow(here["format"]) != flow(there["format"])) {
    differ("format", here["format"], there["format"]);
    return out;
  }
  differ("code version", here["code_version"], there["code_version"]);
  // The base scenario key by key: a changed file and a changed base.set both show here.
  std::map<std::string, std::string> a, b;
  std::vector<std::string> order;
  const auto split = [](const YAML::Node& list, std::map<std::string, std::string>& m,
                        std::vector<std::string>* keys) {
    for (const auto& l : list) {
      const std::string line = l.as<std::string>();
      const auto colon = line.find(": ");
      const std::string key = line.substr(0, colon);
      m[key] = colon == std::string::npos ? "" : line.substr(colon + 2);
      if (keys) keys->push_back(key);
    }
  };
  split(here["base_resolved"], a, &order);
  split(there["base_resolved"], b, nullptr);
  for (const auto& [k, v] : b)
    if (!a.count(k)) order.push_back(k);
  for (const std::string& k : order) {
    const auto x = a.find(k), y = b.find(k);
    const std::string vx = x == a.end() ? "(unset)" : x->second;
    const std::string vy = y == b.end() ? "(unset)" : y->second;
    if (vx != vy)
      out.push_back(fmt::format("base scenario key {}: {} in {}, {} in {}", k, vx, here_name, vy,
                                there_name));
  }
  const YAML::Node ex = here["expanded"], ey = there["expanded"];
  std::vector<std::string> keys;
  for (const auto& kv : ex) keys.push_back(kv.first.Scalar());
  for (const auto& kv : ey)
    if (!ex[kv.first.Scalar()]) keys.push_back(kv.first.Scalar());
  for (const std::string& k : keys) {
    if ((k == "verdicts" || k == "grid" || k == "sampling") && ex[k] && ey[k] && ex[k].IsMap() &&
        ey[k].IsMap()) {
      std::vector<std::string> sub;
      for (const auto& kv : ex[k]) sub.push_back(kv.first.Scalar());
      for (const auto& kv : ey[k])
        if (!ex[k][kv.first.Scalar()]) sub.push_back(kv.first.Scalar());
      for (const std::string& s2 : sub) differ(k + "." + s2, ex[k][s2], ey[k][s2]);
    } else {
      differ(k == "base_set" ? "base.set" : k, ex[k], ey[k]);
    }
  }
  if (out.empty() && flow(here["fingerprint"]) != flow(there["fingerprint"]))
    differ("fingerprint", here["fingerprint"], there["fingerprint"]);
  return out;
}

std::string joined(const std::vector<std::string>& items) {
  std::string s;
  for (std::size_t i = 0; i < items.size() && i < 8; ++i) s += (i ? "; " : "") + items[i];
  if (items.size() > 8) s += fmt::format("; and {} more", items.size() - 8);
  return s;
}

}  // namespace suspftc::campaign::detail
