#pragma once
// What suspd and susp share of their command lines (CLI11): --help prints the help and exits
// 0; a usage error prints CLI11's message and exits with the program's usage code.
#include <CLI/CLI.hpp>
#include <optional>

namespace suspftc {

// Parses the command line. nullopt: it parsed, run; otherwise the code for main to return.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv, int usage_code) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return usage_code;
  }
  return std::nullopt;
}

}  // namespace suspftc
