#include "sim/config.hpp"

#include <numbers>

namespace hoverlink::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::array<double, 3> three_or(ConfigReader& r, std::string_view key, std::array<double, 3> fb,
                               Range range) {
  if (!r.has(key)) {
    return fb;
  }
  const auto v = r.numbers(key, 3, range);
  return {v[0], v[1], v[2]};
}

std::array<double, 3> three_deg_or(ConfigReader& r, std::string_view key,
                                   std::array<double, 3> fb_rad, Range range_deg) {
  const auto deg =
      three_or(r, key, {fb_rad[0] / kDeg, fb_rad[1] / kDeg, fb_rad[2] / kDeg}, range_deg);
  return {deg[0] * kDeg, deg[1] * kDeg, deg[2] * kDeg};
}

double deg_or(ConfigReader& r, std::string_view key, double fb_rad, Range range_deg) {
  return r.number_or(key, fb_rad / kDeg, range_deg) * kDeg;
}

TimeWindow window(ConfigReader& r, TimeWindow fb) {
  TimeWindow w;
  w.start_s = r.number_or("start_s", fb.start_s, {0, 1e7, "s"});
  w.end_s = r.number_or("end_s", fb.end_s, {0, 1e7, "s"});
  if (w.end_s < w.start_s) {
    throw r.error_at("end_s", "must not be before start_s");
  }
  return w;
}

InitialConfig parse_initial(ConfigReader r) {
  InitialConfig c;
  c.position_m = three_or(r, "position_m", c.position_m, {-1e4, 1e4, "m"});
  c.on_ground = r.boolean_or("on_ground", c.on_ground);
  c.yaw_rad = deg_or(r, "yaw_deg", c.yaw_rad, {-360, 360, "deg"});
  r.finish();
  return c;
}

GroundConfig parse_ground(ConfigReader r) {
  GroundConfig c;
  c.enabled = r.boolean_or("enabled", c.enabled);
  c.natural_frequency_hz =
      r.number_or("natural_frequency_hz", c.natural_frequency_hz, {1, 200, "Hz"});
  c.damping_ratio = r.number_or("damping_ratio", c.damping_ratio, {0, 5, ""});
  c.friction_coefficient = r.number_or("friction_coefficient", c.friction_coefficient, {0, 5, ""});
  c.liftoff_debounce_s = r.number_or("liftoff_debounce_s", c.liftoff_debounce_s, {0, 1, "s"});
  c.ground_effect = r.boolean_or("ground_effect", c.ground_effect);
  r.finish();
  return c;
}

WindConfig parse_wind(ConfigReader r) {
  WindConfig c;
  c.steady_m_s = three_or(r, "steady_m_s", c.steady_m_s, {-50, 50, "m/s"});
  {
    auto cw = r.child_or_empty("crosswind");
    auto& x = c.crosswind;
    x.enabled = cw.boolean_or("enabled", x.enabled);
    x.speed_m_s = cw.number_or("speed_m_s", x.speed_m_s, {0, 50, "m/s"});
    x.window = window(cw, x.window);
    x.blows_toward_rad = deg_or(cw, "blows_toward_deg", x.blows_toward_rad, {-360, 360, "deg"});
    x.ramp_s = cw.number_or("ramp_s", x.ramp_s, {0, 100, "s"});
    if (2.0 * x.ramp_s > x.window.end_s - x.window.start_s) {
      throw cw.error_at("ramp_s", "the two ramps do not fit in the window");
    }
    cw.finish();
  }
  {
    auto tb = r.child_or_empty("turbulence");
    auto& t = c.turbulence;
    const std::string model =
        tb.choice_or("model", "relative", {"none", "relative", "mil_f_8785c"});
    t.model = model == "none"       ? TurbulenceModel::kNone
              : model == "relative" ? TurbulenceModel::kRelative
                                    : TurbulenceModel::kMilF8785C;
    t.intensity = three_or(tb, "intensity", t.intensity, {0, 2, "fraction of the mean wind"});
    t.scale_length_m = three_or(tb, "scale_length_m", t.scale_length_m, {0.01, 2000, "m"});
    t.altitude_m = tb.number_or("altitude_m", t.altitude_m, {0, 1000, "m"});
    if (tb.has("w20_m_s")) {
      t.w20_m_s = tb.number("w20_m_s", {0, 50, "m/s"});
    }
    t.airspeed_floor_m_s =
        tb.number_or("airspeed_floor_m_s", t.airspeed_floor_m_s, {0.01, 50, "m/s"});
    t.update_rate_hz = tb.number_or("update_rate_hz", t.update_rate_hz, {1, 100000, "Hz"});
    tb.finish();
  }
  r.finish();
  return c;
}

ImuConfig parse_imu(ConfigReader r) {
  ImuConfig c;
  c.rate_hz = r.number_or("rate_hz", c.rate_hz, {1, 10000, "Hz"});
  c.latency_s = r.number_or("latency_s", c.latency_s, {0, 1, "s"});
  const Range dens{0, 1, "per sqrt(Hz)"};
  c.gyro_noise_density_rad_s_rthz =
      r.number_or("gyro_noise_density_rad_s_rthz", c.gyro_noise_density_rad_s_rthz, dens);
  c.gyro_bias_random_walk_rad_s_rts =
      r.number_or("gyro_bias_random_walk_rad_s_rts", c.gyro_bias_random_walk_rad_s_rts, dens);
  c.gyro_bias_initial_rad_s =
      r.number_or("gyro_bias_initial_rad_s", c.gyro_bias_initial_rad_s, {0, 1, "rad/s"});
  c.accel_noise_density_m_s2_rthz =
      r.number_or("accel_noise_density_m_s2_rthz", c.accel_noise_density_m_s2_rthz, {0, 10});
  c.accel_bias_random_walk_m_s2_rts =
      r.number_or("accel_bias_random_walk_m_s2_rts", c.accel_bias_random_walk_m_s2_rts, {0, 10});
  c.accel_bias_initial_m_s2 =
      r.number_or("accel_bias_initial_m_s2", c.accel_bias_initial_m_s2, {0, 10, "m/s^2"});
  c.angle_noise_rad = three_deg_or(r, "angle_noise_deg", c.angle_noise_rad, {0, 10, "deg"});
  c.angle_bias_sigma_rad =
      three_deg_or(r, "angle_bias_sigma_deg", c.angle_bias_sigma_rad, {0, 30, "deg"});
  c.angle_bias_time_constant_s =
      r.number_or("angle_bias_time_constant_s", c.angle_bias_time_constant_s, {0.01, 1e6, "s"});
  r.finish();
  return c;
}

MocapConfig parse_mocap(ConfigReader r) {
  MocapConfig c;
  c.rate_hz = r.number_or("rate_hz", c.rate_hz, {1, 2000, "Hz"});
  c.phase_s = r.number_or("phase_s", c.phase_s, {0, 1, "s"});
  c.latency_s = r.number_or("latency_s", c.latency_s, {0, 1, "s"});
  c.latency_jitter_s = r.number_or("latency_jitter_s", c.latency_jitter_s, {0, 1, "s"});
  c.position_noise_m = r.number_or("position_noise_m", c.position_noise_m, {0, 1, "m"});
  c.orientation_noise_rad =
      deg_or(r, "orientation_noise_deg", c.orientation_noise_rad, {0, 45, "deg"});
  c.dropout_probability = r.number_or("dropout_probability", c.dropout_probability, {0, 1});
  if (r.has("occlusions")) {
    for (auto& w : r.children("occlusions")) {
      c.occlusions.push_back(window(w, {}));
      w.finish();
    }
  }
  c.random_occlusion_rate_hz =
      r.number_or("random_occlusion_rate_hz", c.random_occlusion_rate_hz, {0, 100, "Hz"});
  c.random_occlusion_mean_s =
      r.number_or("random_occlusion_mean_s", c.random_occlusion_mean_s, {0.001, 100, "s"});
  if (r.has("pivot_offset_body_m")) {
    c.pivot_offset_body_m = three_or(r, "pivot_offset_body_m", {}, {-2, 2, "m"});
  }
  r.finish();
  return c;
}

RadioConfig parse_radio(ConfigReader r) {
  RadioConfig c;
  if (r.has("inputs")) {
    const auto v = r.numbers("inputs", 4, {-1, 1, "normalised (thrust, roll, pitch, yaw)"});
    c.inputs = {v[0], v[1], v[2], v[3]};
  }
  r.finish();
  return c;
}

BatteryConfig parse_battery(ConfigReader r) {
  BatteryConfig c;
  c.enabled = r.boolean_or("enabled", c.enabled);
  c.sag_affects_motors = r.boolean_or("sag_affects_motors", c.sag_affects_motors);
  c.initial_state_of_charge =
      r.number_or("initial_state_of_charge", c.initial_state_of_charge, {0, 1, ""});
  r.finish();
  return c;
}

LinkFaults parse_faults(ConfigReader r) {
  LinkFaults f;
  const Range p{0, 1, "probability"};
  f.write_loss_probability = r.number_or("write_loss_probability", f.write_loss_probability, p);
  f.bit_flip_probability = r.number_or("bit_flip_probability", f.bit_flip_probability, p);
  f.insert_probability = r.number_or("insert_probability", f.insert_probability, p);
  f.delete_probability = r.number_or("delete_probability", f.delete_probability, p);
  r.finish();
  return f;
}

}  // namespace

LinkConfig parse_link_config(ConfigReader& section) {
  LinkConfig c;
  c.baud = section.number_or("baud", c.baud, {300, 4e6, "bit/s"});
  c.data_bits = static_cast<int>(section.integer_or("data_bits", c.data_bits, 5, 9));
  const std::string parity = section.choice_or("parity", "none", {"none", "even", "odd"});
  c.parity = parity == "none" ? Parity::kNone : parity == "even" ? Parity::kEven : Parity::kOdd;
  c.stop_bits = section.number_or("stop_bits", c.stop_bits, {1, 2, "bits"});
  if (c.stop_bits != 1.0 && c.stop_bits != 1.5 && c.stop_bits != 2.0) {
    throw section.error_at("stop_bits", "must be 1, 1.5 or 2");
  }
  {
    auto x = section.child_or_empty("xbee");
    auto& b = c.xbee;
    b.ro_chars = static_cast<int>(x.integer_or("ro_chars", b.ro_chars, 0, 255));
    b.max_packet_bytes =
        static_cast<int>(x.integer_or("max_packet_bytes", b.max_packet_bytes, 1, 1024));
    b.input_buffer_bytes =
        static_cast<int>(x.integer_or("input_buffer_bytes", b.input_buffer_bytes, 1, 65536));
    b.output_buffer_bytes =
        static_cast<int>(x.integer_or("output_buffer_bytes", b.output_buffer_bytes, 1, 65536));
    b.processing_latency_s =
        x.number_or("processing_latency_s", b.processing_latency_s, {0, 1, "s"});
    b.rf_bit_rate = x.number_or("rf_bit_rate", b.rf_bit_rate, {1000, 1e8, "bit/s"});
    b.rf_overhead_bytes =
        static_cast<int>(x.integer_or("rf_overhead_bytes", b.rf_overhead_bytes, 0, 255));
    b.cca_s = x.number_or("cca_s", b.cca_s, {0, 0.1, "s"});
    b.ack_s = x.number_or("ack_s", b.ack_s, {0, 0.1, "s"});
    b.ack_wait_s = x.number_or("ack_wait_s", b.ack_wait_s, {0, 0.1, "s"});
    b.backoff_slot_s = x.number_or("backoff_slot_s", b.backoff_slot_s, {0, 0.1, "s"});
    b.mac_retries = static_cast<int>(x.integer_or("mac_retries", b.mac_retries, 0, 15));
    b.attempt_loss_probability =
        x.number_or("attempt_loss_probability", b.attempt_loss_probability, {0, 1});
    if (b.max_packet_bytes > b.input_buffer_bytes) {
      throw x.error_at("max_packet_bytes", "must not exceed input_buffer_bytes");
    }
    x.finish();
  }
  c.uplink = parse_faults(section.child_or_empty("uplink"));
  c.downlink = parse_faults(section.child_or_empty("downlink"));
  section.finish();
  return c;
}

SimConfig parse_sim_config(ConfigReader& section) {
  SimConfig c;
  c.seed = static_cast<std::uint64_t>(section.integer_or("seed", 1, 0, INT64_MAX));
  c.step_s = section.number_or("step_s", c.step_s, {1e-5, 0.01, "s"});
  c.initial = parse_initial(section.child_or_empty("initial"));
  c.ground = parse_ground(section.child_or_empty("ground"));
  c.wind = parse_wind(section.child_or_empty("wind"));
  c.imu = parse_imu(section.child_or_empty("imu"));
  c.mocap = parse_mocap(section.child_or_empty("mocap"));
  c.radio = parse_radio(section.child_or_empty("radio"));
  c.battery = parse_battery(section.child_or_empty("battery"));
  {
    auto link = section.child_or_empty("link");
    c.link = parse_link_config(link);
  }
  section.finish();
  return c;
}

SimConfig load_sim_config(const std::string& file_path) {
  const nlohmann::json doc = ConfigReader::load_file(file_path);
  ConfigReader root(doc, "");
  ConfigReader sim = root.child("sim");
  return parse_sim_config(sim);
}

}  // namespace hoverlink::sim
