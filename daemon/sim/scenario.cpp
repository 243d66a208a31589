#include "sim/scenario.hpp"

#include <filesystem>
#include <stdexcept>

#include "ground/onboard_params.hpp"

namespace hoverlink::sim {
namespace {

TimeWindow parse_window(ConfigReader& r) {
  TimeWindow w;
  w.start_s = r.number("start_s", {0, 1e7, "s"});
  w.end_s = r.number("end_s", {0, 1e7, "s"});
  if (w.end_s <= w.start_s) {
    throw r.error_at("end_s", "must be after start_s");
  }
  return w;
}

std::vector<TimeWindow> parse_windows(ConfigReader& r, std::string_view key) {
  std::vector<TimeWindow> out;
  if (!r.has(key)) {
    return out;
  }
  for (auto& w : r.children(key)) {
    out.push_back(parse_window(w));
    w.finish();
  }
  return out;
}

Condition parse_condition(const std::string& s) {
  if (s == "ready") return Condition::ready;
  if (s == "armed") return Condition::armed;
  if (s == "flying") return Condition::flying;
  if (s == "hovering") return Condition::hovering;
  if (s == "landed") return Condition::landed;
  return Condition::disarmed;
}

ActionKind parse_action_kind(const std::string& s) {
  if (s == "arm") return ActionKind::arm;
  if (s == "takeoff") return ActionKind::takeoff;
  if (s == "goto") return ActionKind::go_to;
  if (s == "land") return ActionKind::land;
  if (s == "kill") return ActionKind::kill;
  if (s == "disarm") return ActionKind::disarm;
  return ActionKind::shutdown;
}

Action parse_action(ConfigReader& r) {
  Action a;
  a.kind = parse_action_kind(
      r.choice("do", {"arm", "takeoff", "goto", "land", "kill", "disarm", "shutdown"}));
  if (r.has("at_s")) {
    a.at_s = r.number("at_s", {0, 1e7, "s"});
  }
  if (r.has("when")) {
    a.when = parse_condition(
        r.choice("when", {"ready", "armed", "flying", "hovering", "landed", "disarmed"}));
  }
  a.after_s = r.number_or("after_s", 0.0, {0, 1e7, "s"});
  if (a.kind == ActionKind::go_to) {
    const auto p = r.numbers("position_m", 3, {-100, 100, "m"});
    a.position = {p[0], p[1], p[2]};
  }
  if (!a.at_s && a.when == Condition::none) {
    throw r.error("an action needs \"at_s\", \"when\" or both");
  }
  r.finish();
  return a;
}

nlohmann::json object_or_empty(ConfigReader& r, std::string_view key) {
  if (!r.has(key)) {
    return nlohmann::json::object();
  }
  const auto& v = r.raw(key);
  if (!v.is_object()) {
    throw r.error_at(key, "expected an object");
  }
  return v;
}

nlohmann::json section_of(const std::string& file, const std::string& key) {
  const nlohmann::json doc = ConfigReader::load_file(file);
  if (!doc.is_object() || !doc.contains(key) || !doc[key].is_object()) {
    throw ConfigError("/" + key, file + " has no \"" + key + "\" object");
  }
  return doc[key];
}

}  // namespace

const char* to_string(ActionKind kind) {
  switch (kind) {
    case ActionKind::arm:
      return "arm";
    case ActionKind::takeoff:
      return "takeoff";
    case ActionKind::go_to:
      return "goto";
    case ActionKind::land:
      return "land";
    case ActionKind::kill:
      return "kill";
    case ActionKind::disarm:
      return "disarm";
    case ActionKind::shutdown:
      return "shutdown";
  }
  return "?";
}

const char* to_string(Condition condition) {
  switch (condition) {
    case Condition::none:
      return "none";
    case Condition::ready:
      return "ready";
    case Condition::armed:
      return "armed";
    case Condition::flying:
      return "flying";
    case Condition::hovering:
      return "hovering";
    case Condition::landed:
      return "landed";
    case Condition::disarmed:
      return "disarmed";
  }
  return "?";
}

std::optional<control::ControllerKind> parse_controller_kind(const std::string& s) {
  if (s == "oic") return control::ControllerKind::oic;
  if (s == "lqr") return control::ControllerKind::lqr;
  if (s == "pid") return control::ControllerKind::pid;
  return std::nullopt;
}

std::optional<estimation::FilterKind> parse_filter_kind(const std::string& s) {
  if (s == "kalman") return estimation::FilterKind::kalman;
  if (s == "finite_difference") return estimation::FilterKind::finite_difference;
  return std::nullopt;
}

Scenario parse_scenario(const nlohmann::json& document, const std::string& default_name) {
  Scenario sc;
  sc.source = document;
  if (!document.is_object()) {
    throw ConfigError("", "a scenario file must be a JSON object");
  }
  ConfigReader root(document, "");
  auto r = root.child("scenario");
  sc.name = r.string_or("name", default_name);
  sc.description = r.string_or("description", "");
  sc.duration_s = r.number("duration_s", {0.1, 1e6, "s"});
  if (r.has("seed")) {
    sc.seed = static_cast<std::uint64_t>(r.integer("seed", 0, INT64_MAX));
  }
  if (r.has("controller")) {
    sc.controller = parse_controller_kind(r.choice("controller", {"oic", "lqr", "pid"}));
  }
  if (r.has("estimator_filter")) {
    sc.estimator_filter =
        parse_filter_kind(r.choice("estimator_filter", {"kalman", "finite_difference"}));
  }
  if (r.has("natnet_version")) {
    const std::string text = r.string("natnet_version");
    const auto v = natnet::Version::parse(text);
    if (!v || !v->supported()) {
      throw r.error_at("natnet_version", "\"" + text +
                                             "\" is not a supported NatNet version "
                                             "(2.5 to 4.x, e.g. \"4.1\")");
    }
    sc.natnet_version = *v;
  }
  if (r.has("actions")) {
    for (auto& a : r.children("actions")) {
      sc.actions.push_back(parse_action(a));
    }
  }
  {
    auto f = r.child_or_empty("faults");
    sc.faults.mocap_dropouts = parse_windows(f, "mocap_dropouts");
    sc.faults.uplink_cuts = parse_windows(f, "uplink_cuts");
    sc.faults.downlink_cuts = parse_windows(f, "downlink_cuts");
    for (const auto& w : parse_windows(f, "link_cuts")) {  // both directions
      sc.faults.uplink_cuts.push_back(w);
      sc.faults.downlink_cuts.push_back(w);
    }
    if (f.has("byte_error_rate")) {
      sc.byte_error_rate = f.number("byte_error_rate", {0, 1, "probability per byte"});
    }
    f.finish();
  }
  if (r.has("windows")) {
    for (auto& w : r.children("windows")) {
      AnalysisWindow aw;
      aw.name = w.string("name");
      aw.window = parse_window(w);
      w.finish();
      sc.windows.push_back(aw);
    }
  }
  r.finish();
  sc.sim_patch = object_or_empty(root, "sim");
  sc.control_patch = object_or_empty(root, "control");
  sc.estimation_patch = object_or_empty(root, "estimation");
  sc.onboard = object_or_empty(root, "onboard");
  sc.safety = object_or_empty(root, "safety");
  root.finish();
  return sc;
}

Scenario load_scenario(const std::string& file_path) {
  const nlohmann::json doc = ConfigReader::load_file(file_path);
  try {
    return parse_scenario(doc, std::filesystem::path(file_path).stem().string());
  } catch (const ConfigError& e) {
    // The same error, naming the file: "config error at <path>: <message> (in <file>)".
    const std::string what = e.what();
    const std::string prefix =
        "config error at " + (e.path().empty() ? std::string("/") : e.path()) + ": ";
    const std::string message = what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what;
    throw ConfigError(e.path(), message + " (in " + file_path + ")");
  }
}

std::string resolve_scenario_path(const std::string& name_or_path, const std::string& config_dir) {
  namespace fs = std::filesystem;
  if (fs::exists(name_or_path)) {
    return name_or_path;
  }
  const fs::path by_name = fs::path(config_dir) / "scenarios" / (name_or_path + ".json");
  if (name_or_path.find('/') == std::string::npos && fs::exists(by_name)) {
    return by_name.string();
  }
  throw std::runtime_error("scenario " + name_or_path + " not found (neither a file nor " +
                           by_name.string() + ")");
}

BatchSetup make_batch_setup(const std::string& config_dir, Scenario scenario,
                            const RunOverrides& overrides) {
  namespace fs = std::filesystem;
  BatchSetup s;
  s.config_dir = config_dir;
  const std::string vehicle_file = (fs::path(config_dir) / "vehicle.json").string();
  const std::string sim_file = (fs::path(config_dir) / "sim.json").string();
  const std::string control_file = (fs::path(config_dir) / "control.json").string();

  nlohmann::json vehicle_json = section_of(vehicle_file, "vehicle");
  nlohmann::json sim_json = section_of(sim_file, "sim");
  nlohmann::json control_json = section_of(control_file, "control");
  nlohmann::json estimation_json = section_of(control_file, "estimation");
  sim_json.merge_patch(scenario.sim_patch);
  control_json.merge_patch(scenario.control_patch);
  estimation_json.merge_patch(scenario.estimation_patch);

  const auto context = [&](const ConfigError& e) {
    return ConfigError(e.path(), std::string(e.what()) + " (section from " + config_dir +
                                     " with the patches of scenario " + scenario.name + ")");
  };
  try {
    ConfigReader vr(vehicle_json, "/vehicle");
    s.vehicle = parse_vehicle_params(vr);
    ConfigReader sr(sim_json, "/sim");
    s.sim = parse_sim_config(sr);
    ConfigReader cr(control_json, "/control");
    s.flight.control = control::parse_control_config(cr);
    ConfigReader er(estimation_json, "/estimation");
    s.flight.estimation = estimation::parse_estimation_config(er);
    ConfigReader orr(scenario.onboard, "/onboard");
    s.flight.onboard = ground::parse_onboard_config(orr);
    ConfigReader sfr(scenario.safety, "/safety");
    s.flight.safety = ground::parse_safety_config(sfr);
  } catch (const ConfigError& e) {
    throw context(e);
  }
  s.flight.vehicle = s.vehicle;

  if (scenario.byte_error_rate) {
    for (LinkFaults* f : {&s.sim.link.uplink, &s.sim.link.downlink}) {
      if (f->bit_flip_probability != 0.0) {
        throw ConfigError("/scenario/faults/byte_error_rate",
                          "given together with sim.link bit_flip_probability: use one of them");
      }
      f->bit_flip_probability = *scenario.byte_error_rate;
    }
  }
  if (scenario.seed) {
    s.sim.seed = *scenario.seed;
  }
  if (overrides.seed) {
    s.sim.seed = *overrides.seed;
  }
  if (scenario.controller) {
    s.flight.control.controller = *scenario.controller;
  }
  if (overrides.controller) {
    s.flight.control.controller = *overrides.controller;
  }
  if (scenario.estimator_filter) {
    s.flight.estimation.filter = *scenario.estimator_filter;
  }
  if (overrides.estimator_filter) {
    s.flight.estimation.filter = *overrides.estimator_filter;
  }
  s.effective_config = {{"vehicle", vehicle_json},     {"sim", sim_json},
                        {"control", control_json},     {"estimation", estimation_json},
                        {"onboard", scenario.onboard}, {"safety", scenario.safety}};
  s.effective_config["sim"]["seed"] = s.sim.seed;
  s.effective_config["control"]["controller"] = control::to_string(s.flight.control.controller);
  s.effective_config["estimation"]["filter"] = estimation::to_string(s.flight.estimation.filter);
  s.scenario = std::move(scenario);
  return s;
}

}  // namespace hoverlink::sim
