#pragma once
// The readers of a scenario's sections, each from its YAML node to its part of the Scenario:
// the car and its model, the road, the controller, observer, ftc, fdi, solver and sensors
// (sections.cpp), and the timeline's events and faults (timeline.cpp). The loader
// (scenario_loader.cpp) applies the overrides and calls them in the document's key order.
// Each throws ScenarioError (SchemaReader::fail) naming the key and its line. Private to the
// config library.
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <string>
#include <vector>

#include "suspftc/config/scenario.hpp"
#include "suspftc/config/schema_reader.hpp"

namespace suspftc::sections {

using Reader = SchemaReader;

// A seed: a whole number >= 0 (a std::uint64_t).
std::uint64_t read_seed(Reader& r, const YAML::Node& n, const std::string& key);
bool read_bool(Reader& r, const YAML::Node& n, const std::string& path);
ControllerMode read_mode(Reader& r, const YAML::Node& n, const std::string& path);

// The car (vehicle:, hydraulics:) and the model (model:); the model starts as the car.
void read_vehicle(Reader& r, const YAML::Node& n, const std::string& path, VehicleParams& p);
void read_hydraulics(Reader& r, const YAML::Node& n, const std::string& path, HydraulicParams& h);
void read_model(Reader& r, const YAML::Node& n, Scenario& s);
RoadSpec read_road(Reader& r, const YAML::Node& n, const std::string& base_dir);
void read_controller(Reader& r, const YAML::Node& c, Scenario& s);
void read_observer(Reader& r, const YAML::Node& n, ObserverConfig& o);
void read_ftc(Reader& r, const YAML::Node& f, FtcConfig& ftc);
void read_fdi(Reader& r, const YAML::Node& d, FdiConfig& c);
void read_solver(Reader& r, const YAML::Node& n, SolverOptions& o);
void read_sensors(Reader& r, const YAML::Node& n, SensorRanges& ranges, SensorNoise& noise);
void read_initial_state(Reader& r, const YAML::Node& init, Scenario& s);

// The timeline (timeline.cpp).
FaultSpec read_fault(Reader& r, const YAML::Node& n, const std::string& p);
ActuatorFaultSpec read_actuator_fault(Reader& r, const YAML::Node& n, const std::string& p);
void read_events(Reader& r, const YAML::Node& ev, std::vector<TimelineEvent>& events);

}  // namespace suspftc::sections
