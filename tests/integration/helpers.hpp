#pragma once
// Shared helpers of the integration tests: scratch folders, file reading, status polling.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "suspftc/dds/client.hpp"

namespace suspftc::testing {

inline const std::string kScenarios = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/";

// A fresh scratch folder per test and process.
inline std::filesystem::path temp_dir(const std::string& prefix, const std::string& name) {
  auto p = std::filesystem::temp_directory_path() /
           (prefix + "_" + name + "_" + std::to_string(getpid()));
  std::filesystem::create_directories(p);
  return p;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::vector<std::string> lines_of(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Polls the status until pred holds or the timeout passes.
template <typename Pred>
std::optional<suspftc_msg_ServerStatus> status_until(dds::ServiceClient& c, Pred pred,
                                                     std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto st = c.poll_status(); st && pred(*st)) return st;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return std::nullopt;
}

}  // namespace suspftc::testing
