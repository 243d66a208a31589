#include "sim/batch.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include <fmt/format.h>

#include "estimation/conventions.hpp"
#include "hoverlink/protocol.hpp"
#include "sim/rng.hpp"

#ifndef HOVERLINK_VERSION
#define HOVERLINK_VERSION "unknown"
#endif

namespace hoverlink::sim {
namespace {

// "No such event". clang-tidy 14 reads `has ? t : kInf` in an initialiser as a narrowing
// conversion (infinity "out of range" of double), as in link_model.cpp; the uses say NOLINT.
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

protocol::Key sim_key(std::uint64_t seed) {
  protocol::Key key{};
  std::uint64_t x = stream_seed(seed, Stream::kGround);
  for (std::size_t i = 0; i < key.size(); ++i) {
    if (i % 8 == 0) {
      x = splitmix64(x);
    }
    key[i] = static_cast<std::uint8_t>(x >> (8 * (i % 8)));
  }
  return key;
}

std::uint32_t sim_boot_id(std::uint64_t seed) {
  const auto id = static_cast<std::uint32_t>(splitmix64(seed ^ 0xB007ULL));
  return id == 0 ? 1U : id;
}

link::GroundLinkConfig ground_link_config(const BatchSetup& s) {
  link::GroundLinkConfig c;
  c.key = sim_key(s.sim.seed);
  c.baud = s.sim.link.baud;
  return c;
}

std::size_t column_index(const std::string& name) {
  const auto& cols = ground::GroundCore::log_columns();
  const auto it = std::find(cols.begin(), cols.end(), name);
  if (it == cols.end()) {
    throw std::logic_error("GroundCore::log_columns() has no column " + name);
  }
  return static_cast<std::size_t>(it - cols.begin());
}

nlohmann::json vec_json(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

nlohmann::json direction_json(const LinkDirectionStats& s) {
  return {{"writes", s.writes},
          {"bytes_written", s.bytes_written},
          {"bytes_delivered", s.bytes_delivered},
          {"writes_lost", s.writes_lost},
          {"packets", s.packets},
          {"packets_lost", s.packets_lost},
          {"rf_attempts", s.rf_attempts},
          {"input_overflow_bytes", s.input_overflow_bytes},
          {"output_overflow_bytes", s.output_overflow_bytes},
          {"bits_flipped", s.bits_flipped},
          {"bytes_inserted", s.bytes_inserted},
          {"bytes_deleted", s.bytes_deleted}};
}

}  // namespace

// ---- columns ------------------------------------------------------------------------------------

const std::vector<ColumnDoc>& sim_log_columns() {
  static const std::vector<ColumnDoc> kColumns = {
      {"true_x_m", "rigid-body pivot position the mocap measures, without noise (world, m)"},
      {"true_y_m", ""},
      {"true_z_m", ""},
      {"true_vx_mps", "centre-of-gravity velocity (world, m/s)"},
      {"true_vy_mps", ""},
      {"true_vz_mps", ""},
      {"true_phi_rad", "paper angles of the true attitude (rad)"},
      {"true_theta_rad", ""},
      {"true_psi_rad", ""},
      {"true_p_rps", "true body rates p, q, r (body FLU, rad/s)"},
      {"true_q_rps", ""},
      {"true_r_rps", ""},
      {"wind_x_mps", "air velocity acting on the vehicle: mean wind + turbulence (world, m/s)"},
      {"wind_y_mps", ""},
      {"wind_z_mps", ""},
      {"rotor0_thrust_n", "thrust of each rotor, motor order of shim/airframe.h (N)"},
      {"rotor1_thrust_n", ""},
      {"rotor2_thrust_n", ""},
      {"rotor3_thrust_n", ""},
      {"shaft_power_w", "aerodynamic shaft power sum_i k_m Omega_i^3 (W)"},
      {"battery_current_a", "battery current (A)"},
      {"battery_voltage_v", "battery terminal voltage (V)"},
      {"shim_state", "the shim's state inside the vehicle (hl_shim_state; not the telemetry)"},
      {"shim_reason", "the shim's reason of its last state change (hl_shim_reason)"},
      {"on_ground", "1 while a foot touches the floor"},
      {"mech_energy_j", "the paper's metric E = m g (z - z_rest) + 1/2 m |v|^2 + 1/2 w^T J w (J)"},
      {"shaft_energy_j", "rotor shaft energy since the start (J)"},
      {"electrical_energy_j", "electrical energy at the battery terminals since the start (J)"},
  };
  return kColumns;
}

std::vector<std::string> batch_log_columns() {
  std::vector<std::string> cols = ground::GroundCore::log_columns();
  for (const auto& c : sim_log_columns()) {
    cols.emplace_back(c.name);
  }
  return cols;
}

// ---- statistics ---------------------------------------------------------------------------------

void ErrorStats::add(const Eigen::Vector3d& e) {
  if (!e.allFinite()) {
    return;
  }
  ++samples;
  sum += e;
  sum_sq += e.cwiseProduct(e);
  max_abs = max_abs.cwiseMax(e.cwiseAbs());
  max_norm = std::max(max_norm, e.norm());
}

Eigen::Vector3d ErrorStats::mean() const {
  return samples == 0 ? Eigen::Vector3d::Zero()
                      : Eigen::Vector3d(sum / static_cast<double>(samples));
}

Eigen::Vector3d ErrorStats::rms() const {
  return samples == 0 ? Eigen::Vector3d::Zero()
                      : Eigen::Vector3d((sum_sq / static_cast<double>(samples)).cwiseSqrt());
}

double ErrorStats::rms_norm() const {
  return samples == 0 ? 0.0 : std::sqrt(sum_sq.sum() / static_cast<double>(samples));
}

nlohmann::json ErrorStats::to_json() const {
  return {{"samples", samples},     {"mean_m", vec_json(mean())},     {"rms_m", vec_json(rms())},
          {"rms_3d_m", rms_norm()}, {"max_abs_m", vec_json(max_abs)}, {"max_3d_m", max_norm}};
}

// ---- the runner ---------------------------------------------------------------------------------

BatchRunner::BatchRunner(BatchSetup setup)
    : setup_(std::move(setup)),
      nonce_rng_(static_cast<std::uint32_t>(stream_seed(setup_.sim.seed, Stream::kGround))),
      vehicle_(setup_.vehicle, setup_.sim, setup_.scenario.faults, sim_key(setup_.sim.seed).data(),
               sim_boot_id(setup_.sim.seed)),
      core_(setup_.flight),
      link_(ground_link_config(setup_),
            [this] { return static_cast<std::uint32_t>(nonce_rng_()); }),
      bridge_(setup_.scenario.natnet_version, setup_.flight.estimation.motive_up, 1, "quad") {
  sink_ = [this](std::span<const std::uint8_t> frame) {
    vehicle_.uplink_write(now_s_, frame);
    return true;
  };
  link_.on_event = [this](const std::string& e) { record(now_s_, "link: " + e); };
  now_s_ = vehicle_.time();
  link_.on_port_state(true, now_s_);
  link_.set_params(core_.onboard_params());
  next_timer_s_ = now_s_ + timer_period_s_;
  col_mode_ = column_index("mode");
  col_phase_ = column_index("phase");
  col_xref_ = column_index("x_ref_m");
  col_ran_ = column_index("controller_ran");
  row_.reserve(batch_log_columns().size());
  window_stats_.resize(setup_.scenario.windows.size());
  down_chunk_.reserve(256);
  last_shim_state_ = vehicle_.shim().state;
  last_shim_reason_ = vehicle_.shim().reason;
}

BatchRunner::~BatchRunner() = default;

void BatchRunner::record(double t_s, std::string what) {
  events_.push_back({t_s, std::move(what)});
}

void BatchRunner::drain_core_events(double t_s) {
  for (auto& e : core_.drain_events()) {
    record(t_s, "ground: " + e);
  }
}

void BatchRunner::step() {
  vehicle_.advance();
  const double t1 = vehicle_.time();
  const auto& frames = vehicle_.mocap_delivered();
  const auto& bytes = vehicle_.downlink_delivered();
  std::size_t fi = 0;
  std::size_t bi = 0;
  for (;;) {
    // NOLINTBEGIN(bugprone-narrowing-conversions,cppcoreguidelines-narrowing-conversions)
    const double tf = fi < frames.size() ? frames[fi].delivery_s : kInf;
    const double tb = bi < bytes.size() ? bytes[bi].t_s : kInf;
    const double tt = next_timer_s_ <= t1 + 1e-12 ? next_timer_s_ : kInf;
    // NOLINTEND(bugprone-narrowing-conversions,cppcoreguidelines-narrowing-conversions)
    const double tmin = std::min({tf, tb, tt});
    if (tmin == kInf) {
      break;
    }
    if (tb == tmin) {
      // What the daemon's serial read would return: every byte up to the next other event.
      const double until = std::min(tf, tt);
      down_chunk_.clear();
      double last = tb;
      while (bi < bytes.size() && bytes[bi].t_s <= until) {
        down_chunk_.push_back(bytes[bi].byte);
        last = bytes[bi].t_s;
        ++bi;
      }
      on_downlink(down_chunk_, last);
    } else if (tf == tmin) {
      on_mocap(frames[fi++]);
    } else {
      on_timer(tt);
      next_timer_s_ = tt + timer_period_s_;
    }
  }
  vehicle_.run_vehicle();
  note_vehicle_changes();
}

void BatchRunner::on_mocap(const MocapSample& frame) {
  now_s_ = frame.delivery_s;
  const auto sample = bridge_.transfer(frame, now_s_);
  if (sample && core_.on_pose(*sample, now_s_)) {
    control_step(now_s_);
  }
}

void BatchRunner::on_downlink(std::span<const std::uint8_t> bytes, double t_s) {
  now_s_ = t_s;
  link_.on_bytes(bytes, t_s, sink_);
}

void BatchRunner::on_timer(double t_s) {
  now_s_ = t_s;
  if (core_.step_overdue(t_s)) {
    control_step(t_s);
  }
  link_.poll(t_s, sink_);
  run_operator(t_s);
}

void BatchRunner::control_step(double t_s) {
  const auto& health = link_.health(t_s);
  const ground::StepResult result = core_.step(t_s, health);
  link_.set_kill(result.kill);
  if (result.command) {
    link_.send_command(*result.command, t_s, sink_);
  }
  ++control_steps_;
  if (result.controller_ran && result.command) {
    const double u = result.command->thrust_n;
    const double du = u - setup_.vehicle.weight_N();
    const double T = setup_.flight.control.period_s;
    ++effort_.steps;
    effort_.sum_u2_T += u * u * T;
    effort_.sum_du2_T += du * du * T;
    effort_.sum_tau2_T +=
        (static_cast<double>(result.command->tau_phi) * result.command->tau_phi +
         static_cast<double>(result.command->tau_theta) * result.command->tau_theta) *
        T;
  }
  write_row(t_s, result);
  drain_core_events(t_s);
}

void BatchRunner::write_row(double t_s, const ground::StepResult& result) {
  const auto& ground_row = core_.last_row();
  const World& w = vehicle_.world();
  const Pose truth = interpolate_pose(w.previous_state(), w.state(), t_s);
  const Eigen::Vector3d pivot =
      truth.position_m + truth.attitude * vehicle_.mocap().pivot_offset_body_m();
  const auto angles = estimation::angles_from_quaternion(truth.attitude);

  // Tracking statistics: true pivot against the reference, while the controller flies.
  if (result.controller_ran) {
    const Eigen::Vector3d ref(ground_row[col_xref_], ground_row[col_xref_ + 1],
                              ground_row[col_xref_ + 2]);
    const Eigen::Vector3d e = pivot - ref;
    const auto phase = static_cast<control::FlightPhase>(static_cast<int>(ground_row[col_phase_]));
    auto it = std::find_if(phase_stats_.begin(), phase_stats_.end(),
                           [&](const auto& p) { return p.first == phase; });
    if (it == phase_stats_.end()) {
      phase_stats_.emplace_back(phase, ErrorStats{});
      it = phase_stats_.end() - 1;
    }
    it->second.add(e);
    for (std::size_t i = 0; i < setup_.scenario.windows.size(); ++i) {
      if (setup_.scenario.windows[i].window.contains(t_s)) {
        window_stats_[i].add(e);
      }
    }
    flew_ = true;
    max_tilt_rad_ =
        std::max(max_tilt_rad_,
                 std::acos(std::clamp((truth.attitude * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0)));
  }
  max_height_m_ = std::max(max_height_m_, pivot.z());
  if (!log_) {
    return;
  }
  const PlantOutputs out = w.outputs();
  const auto& shim = vehicle_.shim();
  const auto& energy = vehicle_.energy();
  row_.assign(ground_row.begin(), ground_row.end());
  const Eigen::Vector3d& wind = w.wind();
  const double extra[] = {pivot.x(),
                          pivot.y(),
                          pivot.z(),
                          truth.velocity_m_s.x(),
                          truth.velocity_m_s.y(),
                          truth.velocity_m_s.z(),
                          angles.phi,
                          angles.theta,
                          angles.psi,
                          truth.body_rate_rad_s.x(),
                          truth.body_rate_rad_s.y(),
                          truth.body_rate_rad_s.z(),
                          wind.x(),
                          wind.y(),
                          wind.z(),
                          out.rotor_thrust_N[0],
                          out.rotor_thrust_N[1],
                          out.rotor_thrust_N[2],
                          out.rotor_thrust_N[3],
                          out.shaft_power_W,
                          out.battery_current_A,
                          out.battery_voltage_V,
                          static_cast<double>(shim.state),
                          static_cast<double>(shim.reason),
                          w.plant().on_ground() ? 1.0 : 0.0,
                          energy.mechanical_energy_J,
                          energy.shaft_energy_J,
                          energy.electrical_energy_J};
  static_assert(sizeof(extra) / sizeof(extra[0]) == 28);
  row_.insert(row_.end(), std::begin(extra), std::end(extra));
  log_->row(t_s, row_);
}

void BatchRunner::note_vehicle_changes() {
  const auto& shim = vehicle_.shim();
  if (shim.state != last_shim_state_) {
    record(vehicle_.time(),
           fmt::format("vehicle: {} -> {} ({})", protocol::vehicle_state_name(last_shim_state_),
                       protocol::vehicle_state_name(shim.state),
                       protocol::vehicle_reason_name(shim.reason)));
    last_shim_state_ = shim.state;
    last_shim_reason_ = shim.reason;
  }
  if (!vehicle_.world().plant().events().empty()) {
    for (const auto& e : vehicle_.take_contact_events()) {
      contacts_.push_back(e);
      record(e.t_s, fmt::format("plant: {} (vertical {:.3f} m/s, horizontal {:.3f} m/s)",
                                e.kind == ContactEventKind::kTouchdown ? "touchdown" : "liftoff",
                                e.vertical_speed_m_s, e.horizontal_speed_m_s));
    }
  }
}

// ---- operator -----------------------------------------------------------------------------------

bool BatchRunner::condition_holds(Condition c, double t_s) {
  using ground::Mode;
  switch (c) {
    case Condition::none:
      return true;
    case Condition::ready: {
      const auto& h = link_.health(t_s);
      const bool vehicle_idle = h.vehicle_state && (*h.vehicle_state == HL_SHIM_DISARMED ||
                                                    *h.vehicle_state == HL_SHIM_LANDED);
      return h.alive && h.params.applied && vehicle_idle && core_.estimator().health(t_s).fresh &&
             core_.mode() == Mode::disarmed;
    }
    case Condition::armed:
      return core_.mode() == Mode::armed;
    case Condition::flying:
      return core_.mode() == Mode::flying;
    case Condition::hovering:
      return core_.mode() == Mode::flying && core_.phase(t_s) == control::FlightPhase::hover;
    case Condition::landed: {
      const auto& h = link_.health(t_s);
      return core_.mode() == Mode::landed ||
             (h.vehicle_state && *h.vehicle_state == HL_SHIM_LANDED);
    }
    case Condition::disarmed:
      return core_.mode() == Mode::disarmed;
  }
  return false;
}

void BatchRunner::run_operator(double t_s) {
  const auto& actions = setup_.scenario.actions;
  while (next_action_ < actions.size()) {
    const Action& a = actions[next_action_];
    if (a.at_s && t_s + 1e-9 < *a.at_s) {
      return;
    }
    if (a.when != Condition::none) {
      if (!condition_holds(a.when, t_s)) {
        condition_since_s_ = -1.0;
        return;
      }
      if (condition_since_s_ < 0.0) {
        condition_since_s_ = t_s;
      }
      if (t_s - condition_since_s_ + 1e-9 < a.after_s) {
        return;
      }
    } else if (a.at_s && t_s + 1e-9 < *a.at_s + a.after_s) {
      return;
    }
    perform(a, t_s);
    ++next_action_;
    condition_since_s_ = -1.0;
  }
}

void BatchRunner::perform(const Action& a, double t_s) {
  ground::OperatorResult r;
  switch (a.kind) {
    case ActionKind::arm:
      r = core_.arm(t_s, link_.health(t_s));
      break;
    case ActionKind::takeoff:
      r = core_.takeoff(t_s);
      break;
    case ActionKind::go_to:
      r = core_.go_to(t_s, a.position);
      break;
    case ActionKind::land:
      r = core_.land(t_s);
      break;
    case ActionKind::disarm:
      r = core_.disarm(t_s);
      break;
    case ActionKind::shutdown:
      r = core_.request_shutdown(t_s);
      break;
    case ActionKind::kill: {
      const auto result = core_.kill(t_s);
      link_.set_kill(true);
      if (result.command) {
        link_.send_command(*result.command, t_s, sink_);
      }
      r = {true, "KILL sent"};
      break;
    }
  }
  record(t_s,
         fmt::format("operator {}: {}{}", to_string(a.kind), r.ok ? "" : "REFUSED: ", r.message));
  drain_core_events(t_s);
}

// ---- results ------------------------------------------------------------------------------------

nlohmann::json BatchRunner::sidecar() const {
  nlohmann::json columns = nlohmann::json::array();
  for (const auto& c : sim_log_columns()) {
    columns.push_back({{"name", c.name}, {"meaning", c.meaning}});
  }
  nlohmann::json states = nlohmann::json::object();
  for (std::uint8_t s = HL_SHIM_DISARMED; s <= HL_SHIM_LANDED; ++s) {
    states[std::to_string(s)] = protocol::vehicle_state_name(s);
  }
  nlohmann::json reasons = nlohmann::json::object();
  for (std::uint8_t r = HL_REASON_NONE; r <= HL_REASON_THRUST_NOT_ZERO; ++r) {
    reasons[std::to_string(r)] = protocol::vehicle_reason_name(r);
  }
  const auto& sc = setup_.scenario;
  return {{"generator", "hoverlink-sim batch"},
          {"version", HOVERLINK_VERSION},
          {"time_axis", "virtual (simulated) seconds from the start of the run"},
          {"scenario", sc.name},
          {"scenario_file", setup_.scenario_path},
          {"scenario_source", sc.source},
          {"config_dir", setup_.config_dir},
          {"config", setup_.effective_config},
          {"seed", setup_.sim.seed},
          {"controller", control::to_string(setup_.flight.control.controller)},
          {"estimator_filter", estimation::to_string(setup_.flight.estimation.filter)},
          {"natnet_version", sc.natnet_version.to_string()},
          {"ground", core_.log_sidecar()},
          {"sim_columns", columns},
          {"shim_state_codes", states},
          {"shim_reason_codes", reasons}};
}

nlohmann::json BatchRunner::summary() const {
  const auto& sc = setup_.scenario;
  const auto& shim = vehicle_.shim();
  const auto& energy = vehicle_.energy();
  const auto& vs = vehicle_.stats();
  const World& w = vehicle_.world();
  const double T = setup_.flight.control.period_s;

  nlohmann::json phases = nlohmann::json::object();
  for (const auto& [phase, stats] : phase_stats_) {
    phases[control::to_string(phase)] = stats.to_json();
  }
  nlohmann::json windows = nlohmann::json::object();
  for (std::size_t i = 0; i < sc.windows.size(); ++i) {
    auto j = window_stats_[i].to_json();
    j["start_s"] = sc.windows[i].window.start_s;
    j["end_s"] = sc.windows[i].window.end_s;
    windows[sc.windows[i].name] = j;
  }
  nlohmann::json touchdowns = nlohmann::json::array();
  for (const auto& c : contacts_) {
    if (c.kind == ContactEventKind::kTouchdown) {
      touchdowns.push_back({{"t_s", c.t_s},
                            {"vertical_speed_mps", c.vertical_speed_m_s},
                            {"horizontal_speed_mps", c.horizontal_speed_m_s}});
    }
  }
  const double sim_time = vehicle_.time();
  const auto& link_health = link_.health();
  const auto& mocap = vehicle_.mocap().stats();
  const auto& bridge = bridge_.stats();
  const auto est = core_.estimator().health(sim_time);
  const auto& sc_counters = shim.counters;

  nlohmann::json summary = {
      {"scenario", sc.name},
      {"controller", control::to_string(setup_.flight.control.controller)},
      {"estimator_filter", estimation::to_string(setup_.flight.estimation.filter)},
      {"seed", setup_.sim.seed},
      {"natnet_version", sc.natnet_version.to_string()},
      {"duration_s", sc.duration_s},
      {"simulated_s", sim_time},
      {"outcome",
       {{"vehicle_state", protocol::vehicle_state_name(shim.state)},
        {"vehicle_reason", protocol::vehicle_reason_name(shim.reason)},
        {"ground_mode", ground::to_string(core_.mode())},
        {"on_ground", w.plant().on_ground()},
        {"flew", flew_},
        {"airborne_s", energy.airborne_s},
        {"max_height_m", max_height_m_},
        {"max_tilt_deg", max_tilt_rad_ * kRadToDeg},
        {"final_position_m", vec_json(vehicle_.true_pivot_position())},
        {"touchdowns", touchdowns}}},
      {"tracking",
       {{"what",
         "true rigid-body pivot minus the reference, at each control step that ran the "
         "controller"},
        {"phases", phases},
        {"windows", windows}}},
      {"energy",
       {{"paper_metric",
         {{"formula",
           "E(t) = m g (z - z_rest) + 1/2 m |v|^2 + 1/2 w^T J w: potential plus "
           "kinetic energy of the vehicle (a function of the state only); reported "
           "as its time integral and mean over the run"},
          {"integral_J_s", energy.mechanical_energy_integral_J_s},
          {"mean_J", sim_time > 0 ? energy.mechanical_energy_integral_J_s / sim_time : 0.0},
          {"max_J", energy.max_mechanical_energy_J}}},
        {"control_effort",
         {{"steps", effort_.steps},
          {"period_s", T},
          {"sum_u2_T_N2s", effort_.sum_u2_T},
          {"sum_u_minus_mg_2_T_N2s", effort_.sum_du2_T},
          {"sum_tau2_T_rad2_s3", effort_.sum_tau2_T}}},
        {"rotor_shaft_energy_J", energy.shaft_energy_J},
        {"electrical_energy_J", energy.electrical_energy_J},
        {"charge_used_mAh", w.state().charge_used_C / 3.6},
        {"mean_shaft_power_airborne_W",
         energy.airborne_s > 0 ? energy.shaft_energy_J / energy.airborne_s : 0.0}}},
      {"link",
       {{"uplink", direction_json(vehicle_.link().uplink().stats())},
        {"downlink", direction_json(vehicle_.link().downlink().stats())},
        {"cut_bytes", {{"uplink", vs.uplink_bytes_cut}, {"downlink", vs.downlink_bytes_cut}}},
        {"ground",
         {{"sessions", link_health.sessions},
          {"commands_sent", link_health.commands_sent},
          {"heartbeats_sent", link_health.heartbeats_sent},
          {"params_sent", link_health.params_sent},
          {"syncs_sent", link_health.syncs_sent},
          {"bytes_sent", link_health.bytes_sent},
          {"telemetry_received", link_health.telemetry_received},
          {"params_applied", link_health.params.applied},
          {"rx_accepted", link_health.ground_rx.frames_accepted},
          {"rx_crc_failures", link_health.ground_rx.crc_failures},
          {"rx_auth_failures", link_health.ground_rx.auth_failures},
          {"rx_gaps", link_health.ground_rx.gaps},
          {"rx_framing_errors",
           link_health.ground_rx.framing_errors + link_health.ground_rx.oversize},
          {"rx_malformed", link_health.ground_rx.malformed},
          {"vehicle_rx_crc_failures", link_health.vehicle_rx.crc_failures},
          {"rtt_mean_ms", link_health.rtt.mean_s * 1e3},
          {"rtt_max_ms", link_health.rtt.max_s * 1e3},
          {"uplink_loss", link_health.uplink_loss},
          {"downlink_loss", link_health.downlink_loss}}},
        {"vehicle",
         {{"commands", sc_counters.commands},
          {"heartbeats", sc_counters.heartbeats},
          {"bad_command", sc_counters.bad_command},
          {"sessions", sc_counters.sessions},
          {"params_applied", sc_counters.params_applied},
          {"tx_frames", sc_counters.tx_frames},
          {"tx_dropped_telemetry", sc_counters.tx_dropped_telemetry},
          {"mixer_saturations", sc_counters.mixer_saturations},
          {"mixer_clamps", sc_counters.mixer_clamps},
          {"rx_overflow_bytes", vehicle_.host().rx_overflow_bytes}}}}},
      {"mocap",
       {{"exposures", mocap.exposures},
        {"dropped_random", mocap.dropped},
        {"dropped_window", vs.mocap_frames_dropped_window},
        {"invalid", mocap.invalid},
        {"natnet_frames", bridge.frames_encoded},
        {"natnet_bytes", bridge.bytes},
        {"natnet_parse_errors", bridge.parse_errors + bridge.encode_failures},
        {"estimator_accepted", est.accepted},
        {"estimator_rejected", est.rejected_total()},
        {"estimator_reinitialisations", est.reinitialisations}}},
      {"control_steps", control_steps_},
      {"events", events_.size()}};
  return summary;
}

BatchResult BatchRunner::run(const std::string& csv_path) {
  BatchResult result;
  if (!csv_path.empty()) {
    log_ = std::make_unique<FlightLog>(csv_path, batch_log_columns(), sidecar());
    result.csv_path = csv_path;
  }
  const double dt = vehicle_.step_s();
  const auto steps =
      static_cast<std::uint64_t>(std::llround((setup_.scenario.duration_s - vehicle_.time()) / dt));
  for (std::uint64_t k = 0; k < steps; ++k) {
    step();
  }
  result.summary = summary();
  result.events = events_;
  result.window_stats = window_stats_;
  if (log_) {
    nlohmann::json events = nlohmann::json::array();
    for (const auto& e : events_) {
      events.push_back({{"t_s", e.t_s}, {"what", e.what}});
    }
    log_->annotate("summary", result.summary);
    log_->annotate("events", events);
    log_->close();
  }
  return result;
}

std::string batch_log_stem(const BatchSetup& setup) {
  std::string stem =
      setup.scenario.name + "-" + control::to_string(setup.flight.control.controller);
  if (setup.flight.estimation.filter != estimation::FilterKind::kalman) {
    stem += std::string("-") + estimation::to_string(setup.flight.estimation.filter);
  }
  return stem + "-seed" + std::to_string(setup.sim.seed);
}

BatchResult run_batch(const std::string& config_dir, const std::string& scenario_path,
                      const RunOverrides& overrides, const std::string& out_dir) {
  Scenario scenario = load_scenario(scenario_path);
  BatchSetup setup = make_batch_setup(config_dir, std::move(scenario), overrides);
  setup.scenario_path = scenario_path;
  std::string csv;
  if (!out_dir.empty()) {
    std::filesystem::create_directories(out_dir);
    csv = (std::filesystem::path(out_dir) / (batch_log_stem(setup) + ".csv")).string();
  }
  BatchRunner runner(std::move(setup));
  return runner.run(csv);
}

std::string format_summary(const nlohmann::json& s) {
  std::string out;
  auto v3 = [](const nlohmann::json& a, double scale) {
    return fmt::format("({:7.2f}, {:7.2f}, {:7.2f})", a[0].get<double>() * scale,
                       a[1].get<double>() * scale, a[2].get<double>() * scale);
  };
  out += fmt::format("scenario {}  controller {}  filter {}  seed {}  NatNet {}\n",
                     s["scenario"].get<std::string>(), s["controller"].get<std::string>(),
                     s["estimator_filter"].get<std::string>(), s["seed"].get<std::uint64_t>(),
                     s["natnet_version"].get<std::string>());
  const auto& o = s["outcome"];
  out += fmt::format(
      "outcome: vehicle {} ({}), ground {}, airborne {:.1f} s, max height {:.3f} m, "
      "max tilt {:.1f} deg\n",
      o["vehicle_state"].get<std::string>(), o["vehicle_reason"].get<std::string>(),
      o["ground_mode"].get<std::string>(), o["airborne_s"].get<double>(),
      o["max_height_m"].get<double>(), o["max_tilt_deg"].get<double>());
  out +=
      "tracking (true pivot - reference), mm:            mean (x, y, z)               rms (x, y, "
      "z)      "
      "          max |e| (x, y, z)\n";
  auto line = [&](const std::string& name, const nlohmann::json& st) {
    if (st["samples"].get<std::uint64_t>() == 0) {
      out += fmt::format("  {:<22} no samples\n", name);
      return;
    }
    out +=
        fmt::format("  {:<22} {:>5} steps  {}  {}  {}\n", name, st["samples"].get<std::uint64_t>(),
                    v3(st["mean_m"], 1e3), v3(st["rms_m"], 1e3), v3(st["max_abs_m"], 1e3));
  };
  for (const auto& [name, st] : s["tracking"]["phases"].items()) {
    line("phase " + name, st);
  }
  for (const auto& [name, st] : s["tracking"]["windows"].items()) {
    line("window " + name, st);
  }
  const auto& e = s["energy"];
  out += fmt::format(
      "energy: paper metric integral {:.2f} J s (mean {:.3f} J); sum u^2 T {:.1f} N^2 s, "
      "sum (u-mg)^2 T {:.3f} N^2 s, sum tau^2 T {:.3f}; shaft {:.1f} J, electrical {:.1f} J, "
      "{:.1f} mAh\n",
      e["paper_metric"]["integral_J_s"].get<double>(), e["paper_metric"]["mean_J"].get<double>(),
      e["control_effort"]["sum_u2_T_N2s"].get<double>(),
      e["control_effort"]["sum_u_minus_mg_2_T_N2s"].get<double>(),
      e["control_effort"]["sum_tau2_T_rad2_s3"].get<double>(),
      e["rotor_shaft_energy_J"].get<double>(), e["electrical_energy_J"].get<double>(),
      e["charge_used_mAh"].get<double>());
  const auto& g = s["link"]["ground"];
  out += fmt::format(
      "link: {} commands, {} telemetry, rtt mean {:.1f} ms max {:.1f} ms, loss up {:.4f} "
      "down {:.4f}, crc failures {}\n",
      g["commands_sent"].get<std::uint64_t>(), g["telemetry_received"].get<std::uint64_t>(),
      g["rtt_mean_ms"].get<double>(), g["rtt_max_ms"].get<double>(), g["uplink_loss"].get<double>(),
      g["downlink_loss"].get<double>(), g["rx_crc_failures"].get<std::uint64_t>());
  if (s.contains("speed")) {
    const auto& sp = s["speed"];
    out += fmt::format(
        "speed: {:.1f} s simulated in {:.3f} s wall ({:.0f}x real time), {:.3f} s CPU "
        "({:.0f}x); setup (controller design) {:.3f} s\n",
        s["simulated_s"].get<double>(), sp["wall_s"].get<double>(),
        sp["real_time_factor"].get<double>(), sp.value("cpu_s", 0.0),
        sp.value("real_time_factor_cpu", 0.0), sp.value("setup_s", 0.0));
  }
  return out;
}

}  // namespace hoverlink::sim
