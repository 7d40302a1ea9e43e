#pragma once
// What suspd, suspsim and susp share of their command lines (CLI11): --help prints the help
// and exits 0; a usage error prints one line naming the program and exits with its usage code.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <iostream>
#include <optional>
#include <string>

namespace suspftc {

// A number in [lo, hi]; unlike CLI::Range, NaN is refused (every comparison with it is false,
// so `--rtf nan` passed the range and ran unpaced), and so is text after the number. The
// message names the value, what it is and the range: "1e-12: expected a real-time factor in
// [0.001, 1000]".
inline CLI::Validator finite_in(double lo, double hi, const std::string& what) {
  return CLI::Validator(
      [=](std::string& in) -> std::string {
        double v = 0.0;
        std::size_t used = 0;
        try {
          v = std::stod(in, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == in.size() && std::isfinite(v) && v >= lo && v <= hi) return "";
        return fmt::format("{}: expected {} in [{}, {}]", in, what, lo, hi);
      },
      fmt::format("{} in [{}, {}]", what, lo, hi));
}

// DDS Security, the same on suspd and every susp subcommand (docs/security.md): the PKI
// folder of scripts/make-pki.sh and the identity in it. Empty dir: security off.
struct SecuritySettings {
  std::string dir;
  std::string identity;
  std::string governance = "governance.p7s";
};

inline void add_security_options(CLI::App& app, SecuritySettings& s) {
  app.add_option("--security", s.dir,
                 "DDS Security: the PKI folder of scripts/make-pki.sh (default: security off)")
      ->envname("SUSPFTC_SECURITY_DIR");
  app.add_option("--identity", s.identity,
                 "DDS Security: the identity to join as, a folder of DIR/identities (required with "
                 "--security)")
      ->envname("SUSPFTC_IDENTITY");
  app.add_option("--governance", s.governance,
                 "DDS Security: the governance document, a file of DIR (governance.p7s: "
                 "encrypted; governance-sign.p7s: signed; governance-auth.p7s: authenticated only)")
      ->envname("SUSPFTC_GOVERNANCE");
}

// The usage error of a half-given security setting, or nullopt.
inline std::optional<std::string> security_usage_error(const SecuritySettings& s) {
  if (s.dir.empty() && !s.identity.empty()) {
    return "--identity " + s.identity +
           " needs --security DIR (or SUSPFTC_SECURITY_DIR): the PKI folder it belongs to";
  }
  return std::nullopt;
}

// A usage error as one line, prefixed with the program's name: "susp: --domain: Value 999 not in
// range 0 to 232 (susp --help lists the options)". CLI11's own text spans lines; they are
// joined.
inline std::string usage_error_line(const CLI::App& app, const std::string& what) {
  std::string text = what;
  for (char& c : text)
    if (c == '\n') c = ' ';
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return fmt::format("{}: {} ({} --help lists the options)", app.get_name(), text, app.get_name());
}

// The first word of a command line that is neither an option nor an option's value, when it
// names none of the app's subcommands: what a user mistyped as a subcommand ("" if none).
// CLI11 reports that only as "A subcommand is required", which does not say what was wrong.
inline std::string unknown_subcommand(CLI::App& app, int argc, char** argv) {
  const auto subcommands = app.get_subcommands([](const CLI::App*) { return true; });
  if (subcommands.empty()) return "";
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.rfind("-", 0) == 0) {
      const CLI::Option* opt = app.get_option_no_throw(word.substr(0, word.find('=')));
      // An option given its value as the next word: skip that word too.
      if (opt && word.find('=') == std::string::npos && opt->get_items_expected_min() > 0) ++i;
      continue;
    }
    for (const CLI::App* sub : subcommands)
      if (sub->check_name(word)) return "";
    return word;
  }
  return "";
}

// --version: "<program> <version>" on stdout, exit 0; the version is the build's `git describe`
// (campaign::code_version(), the one a campaign records), passed in by main so that this header
// stays free of the modules.
inline void add_version_flag(CLI::App& app, const std::string& version) {
  app.set_version_flag("--version", app.get_name() + " " + version,
                       "print the program's version (git describe of its build) and exit");
}

// Parses the command line. nullopt: it parsed, run; otherwise the code for main to return.
// A usage error is one line on std::cerr (usage_error_line).
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv, int usage_code) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (const std::string word = unknown_subcommand(app, argc, argv); !word.empty()) {
      std::string names;
      for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
        names += (names.empty() ? "" : ", ") + sub->get_name();
      std::cerr << usage_error_line(
                       app,
                       fmt::format("'{}' is not a subcommand; expected one of: {}", word, names))
                << std::endl;
      return usage_code;
    }
    std::cerr << usage_error_line(app, e.what()) << std::endl;
    return usage_code;
  }
  return std::nullopt;
}

}  // namespace suspftc
