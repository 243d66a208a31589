/*
 * Airframe geometry: where each motor sits and which way it spins. The one definition shared
 * by the onboard mixer and by the simulator's rotor model, so that the two can never disagree.
 *
 * Body frame FLU (see hoverlink/conventions.h). Motors are numbered 0..3 counter-clockwise
 * seen from above:
 *   X layout: 0 front-left (+x,+y), 1 rear-left (-x,+y), 2 rear-right (-x,-y), 3 front-right
 * (+x,-y)
 *   + layout: 0 front (+x), 1 left (+y), 2 rear (-x), 3 right (-y)
 * Motors 0 and 2 spin clockwise seen from above, 1 and 3 counter-clockwise. A rotor spinning
 * clockwise (angular velocity along -z) pushes its reaction torque onto the body along +z:
 * spin sign +1. With per-motor thrust T_i (N), drag-to-thrust ratio k = k_m / k_f (m):
 *   M_x = sum( y_i T_i ),  M_y = sum( -x_i T_i ),  M_z = sum( s_i k T_i ).
 */
#ifndef HOVERLINK_SHIM_AIRFRAME_H
#define HOVERLINK_SHIM_AIRFRAME_H

#include <stdint.h>

#define HL_MOTOR_COUNT 4

/* C declarations, also read by C++ translation units: keep C's typedef. */
/* NOLINTBEGIN(modernize-use-using) */
typedef enum { HL_MIXER_X = 0, HL_MIXER_PLUS = 1 } hl_mixer_layout;

typedef struct {
  float x_m;  /* position along body x */
  float y_m;  /* position along body y */
  float spin; /* +1: reaction torque on the body along +z (rotor turns clockwise from above) */
} hl_motor_geometry;

/* Geometry of motor `index` (0..3) for a layout and an arm length (centre to rotor axis).
 * Returns 0 on success, -1 for an unknown layout or index (then *out is zeroed). */
static inline int hl_airframe_motor(hl_mixer_layout layout, float arm_length_m, int index,
                                    hl_motor_geometry* out) {
  /* cos(45 deg) = sin(45 deg) */
  const float d = 0.70710678118654752f * arm_length_m;
  static const float kSpin[HL_MOTOR_COUNT] = {1.0f, -1.0f, 1.0f, -1.0f};
  static const float kXSigns[HL_MOTOR_COUNT][2] = {{1, 1}, {-1, 1}, {-1, -1}, {1, -1}};
  static const float kPlusUnit[HL_MOTOR_COUNT][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
  out->x_m = 0.0f;
  out->y_m = 0.0f;
  out->spin = 0.0f;
  if (index < 0 || index >= HL_MOTOR_COUNT) {
    return -1;
  }
  if (layout == HL_MIXER_X) {
    out->x_m = kXSigns[index][0] * d;
    out->y_m = kXSigns[index][1] * d;
  } else if (layout == HL_MIXER_PLUS) {
    out->x_m = kPlusUnit[index][0] * arm_length_m;
    out->y_m = kPlusUnit[index][1] * arm_length_m;
  } else {
    return -1;
  }
  out->spin = kSpin[index];
  return 0;
}
/* NOLINTEND(modernize-use-using) */

#endif /* HOVERLINK_SHIM_AIRFRAME_H */
