#include "sim/plant.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "hoverlink/shim/airframe.h"

namespace hoverlink::sim {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

// State vector layout.
constexpr int kP = 0;
constexpr int kV = 3;
constexpr int kQ = 6;  // w, x, y, z
constexpr int kW = 10;
constexpr int kOmega = 13;
constexpr int kCharge = 17;

Matrix3d inertia_matrix(const VehicleParams::Inertia& j) {
  Matrix3d m;
  m << j.xx, j.xy, j.xz, j.xy, j.yy, j.yz, j.xz, j.yz, j.zz;
  return m;
}

Vector3d vec(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

}  // namespace

Plant::Plant(const VehicleParams& vehicle, const SimConfig& config)
    : vehicle_(vehicle), ground_(config.ground), battery_cfg_(config.battery), dt_(config.step_s) {
  if (!(dt_ > 0.0)) {
    throw std::invalid_argument("sim step must be positive");
  }
  inertia_ = inertia_matrix(vehicle.inertia_kg_m2);
  inertia_inv_ = inertia_.inverse();
  const hl_mixer_layout layout = vehicle.layout == AirframeLayout::kX ? HL_MIXER_X : HL_MIXER_PLUS;
  for (int i = 0; i < kRotors; ++i) {
    hl_motor_geometry g{};
    if (hl_airframe_motor(layout, static_cast<float>(vehicle.arm_length_m), i, &g) != 0) {
      throw std::invalid_argument("airframe geometry unavailable");
    }
    // The geometry header works in float; recompute in double from its signs so that the plant
    // keeps full precision while the layout and numbering stay the header's.
    const double unit_x = g.x_m == 0.0f ? 0.0 : (g.x_m > 0.0f ? 1.0 : -1.0);
    const double unit_y = g.y_m == 0.0f ? 0.0 : (g.y_m > 0.0f ? 1.0 : -1.0);
    const double r = layout == HL_MIXER_X ? vehicle.arm_length_m * std::numbers::sqrt2 / 2.0
                                          : vehicle.arm_length_m;
    rotor_pos_[i] = Vector3d(unit_x * r, unit_y * r, vehicle.rotor.height_m);
    spin_[i] = g.spin;
    const double s = vehicle.landing_gear.footprint_scale;
    foot_pos_[i] = Vector3d(unit_x * r * s, unit_y * r * s, -vehicle.landing_gear.cg_height_m);
  }
  for (const auto& f : foot_pos_) {
    max_foot_reach_ = std::max(max_foot_reach_, f.norm());
  }
  const double omega_n = 2.0 * std::numbers::pi * ground_.natural_frequency_hz;
  foot_k_ = vehicle.mass_kg * omega_n * omega_n / kRotors;
  foot_c_ = 2.0 * ground_.damping_ratio * vehicle.mass_kg * omega_n / kRotors;
  battery_capacity_C_ = vehicle.battery.capacity_Ah * 3600.0;
  inv_tau_up_ = 1.0 / vehicle.motor.time_constant_up_s;
  inv_tau_down_ = 1.0 / vehicle.motor.time_constant_down_s;
  inv_mass_ = 1.0 / vehicle.mass_kg;
  if (ground_.enabled) {
    check_contact_stability();
  }
  reset(config.initial);
}

void Plant::check_contact_stability() const {
  // The fastest mode of the vehicle on its feet (vertical, rocking about x and y, yaw, sliding)
  // must stay inside RK4's stability region: |lambda| dt <= 2.5 (the real-axis limit is 2.79).
  double y2 = 0, x2 = 0, r2 = 0;
  for (const auto& f : foot_pos_) {
    y2 += f.y() * f.y() + f.z() * f.z();
    x2 += f.x() * f.x() + f.z() * f.z();
    r2 += f.x() * f.x() + f.y() * f.y();
  }
  const double m = vehicle_.mass_kg;
  const double modes[][3] = {// inertia, stiffness, damping
                             {m, kRotors * foot_k_, kRotors * foot_c_},
                             {inertia_(0, 0), foot_k_ * y2, foot_c_ * y2},
                             {inertia_(1, 1), foot_k_ * x2, foot_c_ * x2},
                             {inertia_(2, 2), foot_k_ * r2, foot_c_ * r2}};
  double fastest = 0.0;
  for (const auto& mode : modes) {
    const double i = mode[0], k = mode[1], c = mode[2];
    const double disc = c * c - 4.0 * i * k;
    const double lambda = disc > 0.0 ? (c + std::sqrt(disc)) / (2.0 * i) : std::sqrt(k / i);
    fastest = std::max(fastest, lambda);
  }
  if (fastest * dt_ > 2.5) {
    throw std::invalid_argument(
        "sim step " + std::to_string(dt_) + " s is too long for the ground contact (fastest mode " +
        std::to_string(fastest) + " 1/s needs a step <= " + std::to_string(2.5 / fastest) +
        " s): lower sim.step_s or sim.ground.natural_frequency_hz / damping_ratio");
  }
}

void Plant::reset(const InitialConfig& initial) {
  PlantState s;
  s.t_s = 0.0;
  s.position_m = vec(initial.position_m);
  s.attitude = Quaterniond(Eigen::AngleAxisd(initial.yaw_rad, Vector3d::UnitZ()));
  s.charge_used_C = (1.0 - battery_cfg_.initial_state_of_charge) * battery_capacity_C_;
  if (initial.on_ground && ground_.enabled) {
    // Static equilibrium on four feet: no settling bounce at the start.
    const double deflection = vehicle_.weight_N() / (kRotors * foot_k_);
    s.position_m.z() = vehicle_.landing_gear.cg_height_m - deflection;
  }
  set_pwm({0.0, 0.0, 0.0, 0.0});
  set_state(s);
}

void Plant::set_pwm(const PwmUs& pwm_us) {
  pwm_us_ = pwm_us;
  for (int i = 0; i < kRotors; ++i) {
    target_speed_[i] = steady_rotor_speed_rad_s(vehicle_.motor, pwm_us[i]);
  }
}

void Plant::set_state(const PlantState& state) {
  state_ = state;
  state_.attitude.normalize();
  time_base_s_ = state.t_s;
  steps_ = 0;
  events_.clear();
  clearing_ = false;
  const Matrix3d r = state_.attitude.toRotationMatrix();
  bool any = false;
  for (int j = 0; j < kRotors; ++j) {
    const Vector3d pc = state_.position_m + r * foot_pos_[j];
    foot_contact_[j] = ground_.enabled && pc.z() < 0.0;
    anchor_[j] = pc.head<2>();
    any = any || foot_contact_[j];
  }
  on_ground_ = any;
}

Plant::Vec Plant::pack() const {
  Vec x;
  x.segment<3>(kP) = state_.position_m;
  x.segment<3>(kV) = state_.velocity_m_s;
  x[kQ] = state_.attitude.w();
  x[kQ + 1] = state_.attitude.x();
  x[kQ + 2] = state_.attitude.y();
  x[kQ + 3] = state_.attitude.z();
  x.segment<3>(kW) = state_.body_rate_rad_s;
  for (int i = 0; i < kRotors; ++i) {
    x[kOmega + i] = state_.rotor_speed_rad_s[i];
  }
  x[kCharge] = state_.charge_used_C;
  return x;
}

void Plant::unpack(const Vec& x) {
  state_.position_m = x.segment<3>(kP);
  state_.velocity_m_s = x.segment<3>(kV);
  state_.attitude = Quaterniond(x[kQ], x[kQ + 1], x[kQ + 2], x[kQ + 3]).normalized();
  state_.body_rate_rad_s = x.segment<3>(kW);
  for (int i = 0; i < kRotors; ++i) {
    state_.rotor_speed_rad_s[i] = std::max(0.0, x[kOmega + i]);
  }
  state_.charge_used_C = x[kCharge];
}

void Plant::derivative(const Vec& x, Vec& dx, PlantOutputs* out) const {
  // Written out in scalars where it is hot (this runs four times per step): the same equations
  // as README.md, "The plant".
  const VehicleParams& vp = vehicle_;
  const Vector3d p(x[kP], x[kP + 1], x[kP + 2]);
  const Vector3d v(x[kV], x[kV + 1], x[kV + 2]);
  // Attitude: the RK4 stages are not unit quaternions; normalise, then R_WB (Eigen's formula).
  const double inv_norm = 1.0 / std::sqrt(x[kQ] * x[kQ] + x[kQ + 1] * x[kQ + 1] +
                                          x[kQ + 2] * x[kQ + 2] + x[kQ + 3] * x[kQ + 3]);
  const double qw = x[kQ] * inv_norm;
  const double qx = x[kQ + 1] * inv_norm;
  const double qy = x[kQ + 2] * inv_norm;
  const double qz = x[kQ + 3] * inv_norm;
  Matrix3d r;
  {
    const double tx = 2.0 * qx, ty = 2.0 * qy, tz = 2.0 * qz;
    const double twx = tx * qw, twy = ty * qw, twz = tz * qw;
    const double txx = tx * qx, txy = ty * qx, txz = tz * qx;
    const double tyy = ty * qy, tyz = tz * qy, tzz = tz * qz;
    r << 1.0 - (tyy + tzz), txy - twz, txz + twy,  //
        txy + twz, 1.0 - (txx + tzz), tyz - twx,   //
        txz - twy, tyz + twx, 1.0 - (txx + tyy);
  }
  const double wx = x[kW], wy = x[kW + 1], wz = x[kW + 2];
  const Vector3d w(wx, wy, wz);

  std::array<double, kRotors> omega{};
  double shaft_power = 0.0;
  const double km = vp.rotor.torque_coefficient_N_m_s2;
  const double kf = vp.rotor.thrust_coefficient_N_s2;
  for (int i = 0; i < kRotors; ++i) {
    omega[i] = std::max(0.0, x[kOmega + i]);
    shaft_power += km * omega[i] * omega[i] * omega[i];
  }

  // Battery: open-circuit voltage linear in the state of charge, series resistance; the
  // electrical power P = shaft / efficiency + avionics sets the current I from
  // P = (V_oc - R I) I.
  const auto& bat = vp.battery;
  const double soc = std::clamp(1.0 - x[kCharge] / battery_capacity_C_, 0.0, 1.0);
  const double nominal_v = bat.cells * bat.nominal_cell_V;
  double current = 0.0;
  double terminal_v = nominal_v;
  {
    const double p_el = shaft_power / bat.drive_efficiency + bat.avionics_power_W;
    if (battery_cfg_.enabled) {
      const double voc =
          bat.cells * (bat.empty_cell_V + (bat.full_cell_V - bat.empty_cell_V) * soc);
      const double res = bat.internal_resistance_ohm;
      if (res > 0.0) {
        const double disc = voc * voc - 4.0 * res * p_el;
        current = disc > 0.0 ? (voc - std::sqrt(disc)) / (2.0 * res) : voc / (2.0 * res);
      } else {
        current = p_el / voc;
      }
      terminal_v = voc - res * current;
    } else {
      current = p_el / nominal_v;
    }
  }
  const double speed_scale =
      battery_cfg_.enabled && battery_cfg_.sag_affects_motors ? terminal_v / nominal_v : 1.0;

  // Rotors: first-order lag toward the steady speed of the PWM map; thrust and drag torque.
  double fz_b = 0.0;  // total thrust, body z
  double mx = 0.0, my = 0.0, mz = 0.0;
  double spin_momentum = 0.0;  // sum s_i omega_i
  double spin_accel = 0.0;     // sum s_i omega_i'
  std::array<double, kRotors> thrust{};
  const bool ground_effect = ground_.enabled && ground_.ground_effect;
  for (int i = 0; i < kRotors; ++i) {
    const double target = target_speed_[i] * speed_scale;
    const double omega_dot =
        (target - omega[i]) * (target > omega[i] ? inv_tau_up_ : inv_tau_down_);
    dx[kOmega + i] = omega_dot;
    const double w2 = omega[i] * omega[i];
    double t_i = kf * w2;
    if (ground_effect) {
      // Cheeseman & Bennett (1955): T_IGE / T_OGE = 1 / (1 - (R / 4h)^2), held at h >= R/2.
      const double h = (p + r * rotor_pos_[i]).z();
      const double ratio = vp.rotor.radius_m / (4.0 * std::max(h, 0.5 * vp.rotor.radius_m));
      t_i /= 1.0 - ratio * ratio;
    }
    thrust[i] = t_i;
    fz_b += t_i;
    mx += rotor_pos_[i].y() * t_i;
    my -= rotor_pos_[i].x() * t_i;
    mz += spin_[i] * km * w2;
    spin_momentum += spin_[i] * omega[i];
    spin_accel += spin_[i] * omega_dot;
  }

  // Drag on the air-relative velocity, body axes: v_air_b = R^T (v - wind).
  const double ax_w = v.x() - wind_.x(), ay_w = v.y() - wind_.y(), az_w = v.z() - wind_.z();
  const Vector3d v_air_b(r(0, 0) * ax_w + r(1, 0) * ay_w + r(2, 0) * az_w,
                         r(0, 1) * ax_w + r(1, 1) * ay_w + r(2, 1) * az_w,
                         r(0, 2) * ax_w + r(1, 2) * ay_w + r(2, 2) * az_w);
  Vector3d drag_b;
  for (int k = 0; k < 3; ++k) {
    drag_b[k] = -vp.drag.linear_N_s_m[k] * v_air_b[k] -
                vp.drag.quadratic_N_s2_m2[k] * std::abs(v_air_b[k]) * v_air_b[k];
  }
  mx -= vp.drag.rotational_N_m_s[0] * wx;
  my -= vp.drag.rotational_N_m_s[1] * wy;
  mz -= vp.drag.rotational_N_m_s[2] * wz;
  Vector3d moment_b(mx, my, mz);

  // Floor contact at the four feet: spring-damper normal force (never pulling), friction from a
  // tangential spring-damper on the foot's anchor, limited to mu * normal force.
  Vector3d contact_w(0.0, 0.0, 0.0);
  int feet = 0;
  if (ground_.enabled && p.z() < max_foot_reach_) {
    for (int j = 0; j < kRotors; ++j) {
      const Vector3d pc = p + r * foot_pos_[j];
      if (pc.z() >= 0.0) {
        continue;
      }
      const Vector3d vc = v + r * w.cross(foot_pos_[j]);
      const double fn = foot_k_ * (-pc.z()) - foot_c_ * vc.z();
      if (fn <= 0.0) {
        continue;
      }
      ++feet;
      Eigen::Vector2d ft = -foot_k_ * (pc.head<2>() - anchor_[j]) - foot_c_ * vc.head<2>();
      const double limit = ground_.friction_coefficient * fn;
      const double mag = ft.norm();
      if (mag > limit) {
        ft *= limit / mag;
      }
      const Vector3d fc(ft.x(), ft.y(), fn);
      contact_w += fc;
      moment_b += foot_pos_[j].cross(r.transpose() * fc);
    }
  }

  // Body force (thrust + drag) to the world: R (F_thrust + F_drag).
  const double fbx = drag_b.x(), fby = drag_b.y(), fbz = fz_b + drag_b.z();
  const double g = vp.gravity_m_s2;
  const double acc_x = (r(0, 0) * fbx + r(0, 1) * fby + r(0, 2) * fbz + contact_w.x()) * inv_mass_;
  const double acc_y = (r(1, 0) * fbx + r(1, 1) * fby + r(1, 2) * fbz + contact_w.y()) * inv_mass_;
  const double acc_z =
      (r(2, 0) * fbx + r(2, 1) * fby + r(2, 2) * fbz + contact_w.z()) * inv_mass_ - g;

  // Rigid body with spinning rotors: J w' = M - w x (J w + h_r) - h_r', h_r = -J_r sum(s_i w_i) z.
  const double jr = vp.rotor.inertia_kg_m2;
  const Matrix3d& jm = inertia_;
  const double hx = jm(0, 0) * wx + jm(0, 1) * wy + jm(0, 2) * wz;
  const double hy = jm(1, 0) * wx + jm(1, 1) * wy + jm(1, 2) * wz;
  const double hz = jm(2, 0) * wx + jm(2, 1) * wy + jm(2, 2) * wz - jr * spin_momentum;
  // M - w x h - h_r'  (h_r' = (0, 0, -J_r sum(s_i w_i')))
  const double bx = moment_b.x() - (wy * hz - wz * hy);
  const double by = moment_b.y() - (wz * hx - wx * hz);
  const double bz = moment_b.z() - (wx * hy - wy * hx) + jr * spin_accel;
  const Matrix3d& ji = inertia_inv_;
  const double wdx = ji(0, 0) * bx + ji(0, 1) * by + ji(0, 2) * bz;
  const double wdy = ji(1, 0) * bx + ji(1, 1) * by + ji(1, 2) * bz;
  const double wdz = ji(2, 0) * bx + ji(2, 1) * by + ji(2, 2) * bz;

  // q' = q (x) (0, w) / 2.
  dx[kP] = v.x();
  dx[kP + 1] = v.y();
  dx[kP + 2] = v.z();
  dx[kV] = acc_x;
  dx[kV + 1] = acc_y;
  dx[kV + 2] = acc_z;
  dx[kQ] = 0.5 * (-qx * wx - qy * wy - qz * wz);
  dx[kQ + 1] = 0.5 * (qw * wx + qy * wz - qz * wy);
  dx[kQ + 2] = 0.5 * (qw * wy + qz * wx - qx * wz);
  dx[kQ + 3] = 0.5 * (qw * wz + qx * wy - qy * wx);
  dx[kW] = wdx;
  dx[kW + 1] = wdy;
  dx[kW + 2] = wdz;
  dx[kCharge] = battery_cfg_.enabled ? current : 0.0;

  if (out != nullptr) {
    const Vector3d force_b(0.0, 0.0, fz_b);
    out->rotor_thrust_N = thrust;
    out->total_thrust_N = fz_b;
    out->drag_force_body_N = drag_b;
    out->contact_force_world_N = contact_w;
    out->moment_body_N_m = moment_b;
    out->acceleration_world_m_s2 = Vector3d(acc_x, acc_y, acc_z);
    out->angular_acceleration_body_rad_s2 = Vector3d(wdx, wdy, wdz);
    out->specific_force_body_m_s2 = (force_b + drag_b + r.transpose() * contact_w) * inv_mass_;
    out->air_velocity_body_m_s = v_air_b;
    out->shaft_power_W = shaft_power;
    out->battery_current_A = current;
    out->battery_voltage_V = terminal_v;
    out->state_of_charge = soc;
    out->feet_in_contact = feet;
  }
}

void Plant::step() {
  // Feet that are clear start the step with their anchor where they are (only needed when a
  // foot can reach the floor within this step).
  if (ground_.enabled &&
      state_.position_m.z() < max_foot_reach_ + (std::abs(state_.velocity_m_s.z()) + 1.0) * dt_) {
    const Matrix3d r0 = state_.attitude.toRotationMatrix();
    for (int j = 0; j < kRotors; ++j) {
      if (!foot_contact_[j]) {
        anchor_[j] = (state_.position_m + r0 * foot_pos_[j]).head<2>();
      }
    }
  }
  const Vec x = pack();
  pre_step_velocity_ = state_.velocity_m_s;
  Vec k1, k2, k3, k4;
  derivative(x, k1, nullptr);
  derivative(x + (0.5 * dt_) * k1, k2, nullptr);
  derivative(x + (0.5 * dt_) * k2, k3, nullptr);
  derivative(x + dt_ * k3, k4, nullptr);
  unpack(x + (dt_ / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
  ++steps_;
  state_.t_s = time_base_s_ + static_cast<double>(steps_) * dt_;
  update_contacts_after_step();
}

void Plant::update_contacts_after_step() {
  if (!ground_.enabled) {
    return;
  }
  const Vector3d& p = state_.position_m;
  const Vector3d& v = state_.velocity_m_s;
  const Vector3d& w = state_.body_rate_rad_s;
  bool any = false;
  const bool can_touch = p.z() < max_foot_reach_;
  if (!can_touch) {
    foot_contact_.fill(false);
  }
  const Matrix3d r = can_touch ? state_.attitude.toRotationMatrix() : Matrix3d::Identity();
  for (int j = 0; j < (can_touch ? kRotors : 0); ++j) {
    const Vector3d pc = p + r * foot_pos_[j];
    const bool contact = pc.z() < 0.0;
    if (contact) {
      any = true;
      if (foot_contact_[j]) {
        // Elasto-plastic friction: when the tangential spring would exceed mu N, the foot slides
        // and its anchor follows.
        const Vector3d vc = v + r * w.cross(foot_pos_[j]);
        const double fn = std::max(0.0, foot_k_ * (-pc.z()) - foot_c_ * vc.z());
        const Eigen::Vector2d e = pc.head<2>() - anchor_[j];
        const double limit = ground_.friction_coefficient * fn;
        if (foot_k_ * e.norm() > limit) {
          anchor_[j] = pc.head<2>() - (limit / foot_k_) * e.normalized();
        }
      }
    }
    foot_contact_[j] = contact;
  }
  const double t = state_.t_s;
  if (any) {
    clearing_ = false;
    if (!on_ground_) {
      // The impact velocity: the velocity at the start of the step in which a foot touched
      // (the contact damper may already have slowed the body by the end of it).
      on_ground_ = true;
      const Vector3d& vi = pre_step_velocity_;
      events_.push_back({ContactEventKind::kTouchdown, t, vi.z(), vi.head<2>().norm()});
    }
  } else if (on_ground_) {
    if (!clearing_) {
      clearing_ = true;
      clear_since_s_ = t;
    }
    if (t - clear_since_s_ >= ground_.liftoff_debounce_s - 1e-12) {
      on_ground_ = false;
      clearing_ = false;
      events_.push_back({ContactEventKind::kLiftoff, clear_since_s_, v.z(), v.head<2>().norm()});
    }
  }
}

PlantOutputs Plant::outputs() const {
  PlantOutputs out;
  Vec dx;
  derivative(pack(), dx, &out);
  return out;
}

std::vector<ContactEvent> Plant::take_events() {
  std::vector<ContactEvent> out;
  out.swap(events_);
  return out;
}

Eigen::Vector3d Plant::angular_momentum_world() const {
  double spin_momentum = 0.0;
  for (int i = 0; i < kRotors; ++i) {
    spin_momentum += spin_[i] * state_.rotor_speed_rad_s[i];
  }
  const Vector3d h_r(0.0, 0.0, -vehicle_.rotor.inertia_kg_m2 * spin_momentum);
  return state_.attitude.toRotationMatrix() * (inertia_ * state_.body_rate_rad_s + h_r);
}

double Plant::rotational_energy_J() const {
  const Vector3d& w = state_.body_rate_rad_s;
  return 0.5 * w.dot(inertia_ * w);
}

}  // namespace hoverlink::sim
