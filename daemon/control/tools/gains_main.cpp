// hoverlink-gains --config FILE [--json]: the gains report of daemon/control (A, B, Q, R, K, P
// and closed-loop eigenvalues of every subsystem). Exits 1 with the solver's message when the
// configuration has no stabilizing solution. `hoverlinkd gains` will be this, folded in.
#include <iostream>

#include <CLI/CLI.hpp>

#include "control/gains_report.hpp"

int main(int argc, char** argv) {
  CLI::App app{"hoverlink gains: LQR/OIC, plain LQR and PID gains from a config file"};
  std::string config_path;
  bool json = false;
  // Until the daemon passes the "vehicle" section's values: the defaults are those of
  // config/vehicle.json (0.5 kg; thrust curve 4 x 0.13 N idle .. 4 x 2.07 N full).
  hoverlink::control::VehicleLimits vehicle;
  vehicle.mass_kg = 0.5;
  vehicle.min_thrust_n = 0.52;
  vehicle.max_thrust_n = 8.29;
  app.add_option("--config", config_path, "config file (its \"control\" section is used)")
      ->required();
  app.add_flag("--json", json, "print JSON instead of text");
  app.add_option("--mass-kg", vehicle.mass_kg, "vehicle mass, kg")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 100.0));
  app.add_option("--gravity", vehicle.gravity, "gravity, m/s^2")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 30.0));
  app.add_option("--min-thrust-n", vehicle.min_thrust_n, "collective thrust lower limit, N")
      ->capture_default_str();
  app.add_option("--max-thrust-n", vehicle.max_thrust_n, "collective thrust upper limit, N")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  return hoverlink::control::run_gains_command(config_path, json, vehicle, std::cout, std::cerr);
}
