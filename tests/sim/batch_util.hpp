// Shared helpers for the batch-mode tests and benchmark: scenario files from config/scenarios,
// patched in memory (JSON merge patch) where a test needs a variant.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "common/config_reader.hpp"
#include "sim/batch.hpp"

namespace hoverlink::sim::testing {

inline std::string config_dir() {
  return std::string(HOVERLINK_SOURCE_DIR) + "/config";
}

inline std::string scenario_file(const std::string& name) {
  return config_dir() + "/scenarios/" + name + ".json";
}

// A scenario from config/scenarios with `patch` merged into the file's JSON.
inline BatchSetup setup_of(const std::string& name, const nlohmann::json& patch = {},
                           const RunOverrides& overrides = {}) {
  nlohmann::json doc = ConfigReader::load_file(scenario_file(name));
  if (!patch.is_null()) {
    doc.merge_patch(patch);
  }
  BatchSetup setup = make_batch_setup(config_dir(), parse_scenario(doc, name), overrides);
  setup.scenario_path = scenario_file(name);
  return setup;
}

inline BatchResult run_scenario(const std::string& name, const nlohmann::json& patch = {},
                                const RunOverrides& overrides = {},
                                const std::string& csv_path = {}) {
  BatchRunner runner(setup_of(name, patch, overrides));
  return runner.run(csv_path);
}

}  // namespace hoverlink::sim::testing
