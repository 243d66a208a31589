// hoverlink-estimator-quality: RMS velocity and rate errors and lag of the estimator on the
// reference trajectory with mocap noise, for the finite difference and the Kalman filter (and
// a sweep of the Kalman jerk densities with --sweep). The table in daemon/estimation/README.md
// is this program's output with the defaults.
#include <cstdio>
#include <numbers>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

#include "estimation/quality.hpp"

namespace {

using hoverlink::estimation::EstimatorConfig;
using hoverlink::estimation::FilterKind;
using hoverlink::estimation::QualityOptions;
using hoverlink::estimation::QualityResult;

constexpr double kDeg = 180.0 / std::numbers::pi;

// A number as printf's %g writes it (the stream's default format), for the sweep's labels.
std::string format_g(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

void row(const std::string& name, const QualityResult& r) {
  std::printf("| %-34s | %6.2f | %7.1f | %5.1f | %7.1f | %6.2f | %5.1f | %6.3f | %6.3f |\n",
              name.c_str(), r.velocity_rms_mps * 1000.0, r.velocity_rms_delay_removed_mps * 1000.0,
              r.velocity_lag_s * 1000.0, r.angle_rate_rms_rps * kDeg,
              r.angle_rate_rms_delay_removed_rps * kDeg, r.angle_rate_lag_s * 1000.0,
              r.position_rms_m * 1000.0, r.angle_rms_rad * kDeg);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Estimator quality on the reference trajectory with mocap noise"};
  QualityOptions options;
  bool sweep = false;
  double attitude_noise_deg = options.attitude_noise_rad * kDeg;
  app.add_option("--rate", options.rate_hz, "mocap rate, Hz")->check(CLI::Range(20.0, 1000.0));
  app.add_option("--position-noise", options.position_noise_m, "position noise std, m");
  app.add_option("--attitude-noise-deg", attitude_noise_deg, "attitude noise std, deg");
  app.add_option("--duration", options.duration_s, "seconds of trajectory")
      ->check(CLI::Range(5.0, 3600.0));
  app.add_option("--seed", options.seed, "noise seed");
  app.add_flag("--sweep", sweep, "also sweep the Kalman jerk densities");
  CLI11_PARSE(app, argc, argv);
  options.attitude_noise_rad = attitude_noise_deg / kDeg;

  std::printf("rate %.0f Hz, noise %.2f mm / %.2f deg, %.0f s, seed %llu\n\n", options.rate_hz,
              options.position_noise_m * 1000.0, attitude_noise_deg, options.duration_s,
              static_cast<unsigned long long>(options.seed));
  std::printf("| %-34s | %6s | %7s | %5s | %7s | %6s | %5s | %6s | %6s |\n", "filter", "v rms",
              "v noise", "v lag", "rate rms", "r noise", "r lag", "p rms", "ang rms");
  std::printf("| %-34s | %6s | %7s | %5s | %7s | %6s | %5s | %6s | %6s |\n", "", "mm/s", "mm/s",
              "ms", "deg/s", "deg/s", "ms", "mm", "deg");
  std::printf("|%s|--------|---------|-------|---------|--------|-------|--------|--------|\n",
              std::string(36, '-').c_str());

  EstimatorConfig fd;
  fd.filter = FilterKind::finite_difference;
  row("finite_difference", hoverlink::estimation::measure_quality(fd, options));
  EstimatorConfig kf;
  kf.kalman.position_noise_m = options.position_noise_m;
  kf.kalman.attitude_noise_rad = options.attitude_noise_rad;
  row("kalman (default)", hoverlink::estimation::measure_quality(kf, options));
  if (sweep) {
    for (const double q : {1.0, 5.0, 20.0, 100.0, 500.0}) {
      for (const double qa : {50.0, 400.0, 3000.0}) {
        EstimatorConfig c = kf;
        c.kalman.position_jerk_psd = q;
        c.kalman.attitude_jerk_psd = qa;
        row("kalman q=" + format_g(q) + " q_att=" + format_g(qa),
            hoverlink::estimation::measure_quality(c, options));
      }
    }
  }
  return 0;
}
