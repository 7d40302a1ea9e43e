#pragma once
// Scenario files (YAML): the one place where configuration is read and validated.
// Unknown keys, wrong types and out-of-range values are errors that name the file, the
// line, the key, the value and what is allowed; nothing runs on a bad file.
#include <stdexcept>
#include <string>
#include <vector>

#include "suspftc/config/scenario.hpp"

namespace suspftc {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An override "dotted.key=value" (the value is YAML: 4.0, [1, 2, 3, 4], smc, ...).
struct Override {
  std::string key;
  std::string value;
};
Override parse_override(const std::string& text);  // throws ScenarioError on a missing '='

// Loads a scenario file and applies overrides before validation, so an override is checked
// exactly as the file would be. Relative paths in the file (road.path) resolve against the
// file's folder.
Scenario load_scenario(const std::string& path, const std::vector<Override>& overrides = {});

// The same from YAML text; `origin` names it in messages, `base_dir` resolves paths.
Scenario parse_scenario(const std::string& yaml_text, const std::string& origin,
                        const std::vector<Override>& overrides = {},
                        const std::string& base_dir = ".");

// A fleet file: a scenario with a `vehicles:` list, each entry an `id` and any scenario keys
// that vehicle has of its own (`road: {seed: 7}`, `events: [...]`). The scenario of vehicle
// `id` is the file with the entry's keys merged over the file's (mappings key by key, any
// other value replaced), then the overrides, checked as one scenario file is: an error names
// the file and the line of the key, the entry's own where it came from there. Scenario's
// fleet_ids lists the ids (load_scenario reads them too). Throws ScenarioError for an id
// the list does not have.
Scenario load_fleet_vehicle(const std::string& path, const std::string& id,
                            const std::vector<Override>& overrides = {});
// The same from YAML text, as parse_scenario.
Scenario parse_fleet_vehicle(const std::string& yaml_text, const std::string& origin,
                             const std::string& id, const std::vector<Override>& overrides = {},
                             const std::string& base_dir = ".");

}  // namespace suspftc
