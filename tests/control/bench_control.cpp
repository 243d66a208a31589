// Control costs (scripts/bench): the DARE (SLICOT SB02OD behind solve_dare, with its PBH
// precondition tests and residual check) for each OIC subsystem of the shipped design, the
// whole gain design from config/control.json (eight DAREs, the PID's bandwidth matching, the
// margins), and the OIC's step, the per-control-step cost the daemon pays every T.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "common/config_reader.hpp"
#include "common/vehicle_params.hpp"
#include "control/config.hpp"
#include "control/controller.hpp"
#include "control/dare.hpp"
#include "control/design.hpp"

namespace hoverlink::control {
namespace {

struct Shipped {
  ControlConfig control;
  VehicleParams vehicle;
};

// config/control.json and config/vehicle.json, as the daemon reads them.
const Shipped& shipped() {
  static const Shipped s = [] {
    const std::string dir = std::string(HOVERLINK_SOURCE_DIR) + "/config/";
    Shipped out;
    const auto control = ConfigReader::load_file(dir + "control.json");
    ConfigReader control_reader(control.at("control"), "/control");
    out.control = parse_control_config(control_reader);
    const auto vehicle = ConfigReader::load_file(dir + "vehicle.json");
    ConfigReader vehicle_reader(vehicle.at("vehicle"), "/vehicle");
    out.vehicle = parse_vehicle_params(vehicle_reader);
    return out;
  }();
  return s;
}

// One subsystem's DARE exactly as design_subsystem poses it: the augmented model of the
// configured form, Q = diag(q), R = r.
void BM_Dare(benchmark::State& state, Subsystem s) {
  const auto& cfg = shipped();
  const LinearModel model =
      augmented_model(s, cfg.control.form, cfg.control.period_s, cfg.vehicle.gravity_m_s2);
  const SubsystemWeights& w = cfg.control.weights_of(s);
  const Eigen::MatrixXd Q =
      Eigen::Map<const Eigen::VectorXd>(w.q.data(), static_cast<Eigen::Index>(w.q.size()))
          .asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, w.r);
  DareOptions options;
  options.state_names = model.states;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    benchmark::DoNotOptimize(solve_dare(model.A, model.B, Q, R, options));
  }
  state.counters["states"] = static_cast<double>(model.size());
}
BENCHMARK_CAPTURE(BM_Dare, z, Subsystem::z)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Dare, x_theta, Subsystem::x_theta)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Dare, y_phi, Subsystem::y_phi)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Dare, psi, Subsystem::psi)->Unit(benchmark::kMicrosecond);

// Everything the daemon designs at start (and `hoverlinkd gains` prints).
void BM_DesignControllers(benchmark::State& state) {
  const auto& cfg = shipped();
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    benchmark::DoNotOptimize(design_controllers(cfg.control, cfg.vehicle.gravity_m_s2));
  }
}
BENCHMARK(BM_DesignControllers)->Unit(benchmark::kMillisecond);

// One control step of the configured controller (OIC): errors in the heading frame, the three
// laws, the integrators with anti-windup, the thrust linearization. A hovering vehicle that
// wobbles a little, so no branch is always taken the same way.
void BM_ControllerStep(benchmark::State& state) {
  const auto& cfg = shipped();
  const ControlDesign design = design_controllers(cfg.control, cfg.vehicle.gravity_m_s2);
  // The limits as GroundCore derives them: all four motors at idle .. at full throttle.
  const ThrustCurve curve = thrust_curve(cfg.vehicle);
  VehicleLimits limits;
  limits.mass_kg = cfg.vehicle.mass_kg;
  limits.gravity = cfg.vehicle.gravity_m_s2;
  limits.min_thrust_n = 4.0 * curve.min_thrust_N();
  limits.max_thrust_n = 4.0 * curve.max_thrust_N();
  auto controller = make_controller(cfg.control, design, limits);
  Reference reference;
  reference.position = Eigen::Vector3d(0.0, 0.0, 0.3);
  VehicleState vehicle;
  double t = 0.0;
  std::size_t k = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    const double phase = 0.37 * static_cast<double>(k++ % 1000);
    vehicle.position = Eigen::Vector3d(0.01 * std::sin(phase), 0.01 * std::cos(phase),
                                       0.3 + 0.005 * std::sin(2 * phase));
    vehicle.angles.phi = 0.01 * std::cos(phase);
    vehicle.angles.theta = -0.01 * std::sin(phase);
    t += cfg.control.period_s;
    benchmark::DoNotOptimize(controller->step(t, vehicle, reference));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ControllerStep)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace hoverlink::control
