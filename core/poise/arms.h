/* Arms, analytic (paper section 5.3). Writes the shoulder X/Y/Z and elbow X of
 * one arm into a pose; collars, wrists and everything else are left alone.
 * Allocation-free; none fails (the result says what was achieved).
 *
 * With a wrist target: the elbow angle follows from the shoulder-target
 * distance (law of cosines over upper arm and forearm); the arm triangle is
 * then swivelled about the shoulder->target axis by `swivel`. Swivel 0 is the
 * natural elbow-down plane: the elbow direction of the hanging arm (pointing
 * back, collar frame -Z) carried to the shoulder->target axis by the shortest
 * rotation from the hanging direction (collar frame -Y): reaching forward the
 * elbow points down, reaching down it points back. (That reference is
 * singular only for a target straight above the shoulder.) Positive swivel
 * lifts the elbow away from the chest on both sides (left: right-handed about
 * the axis, right: mirrored). The wrist lands on the target to rounding
 * (<= 1e-9 m) when reachable; out of reach (too far, or closer than the
 * elbow's flexion limit allows) the arm points at the target with the elbow
 * straight (far) or fully flexed (near) and the miss distance is reported.
 *
 * Without a target: shoulder Z = arm-out (abduction, mirrored for the right),
 * shoulder X = -forward (flexion lifts the arm forward), shoulder Y = 0, elbow
 * X = -bend; then the same swivel about the resulting shoulder->wrist axis.
 *
 * Of the two Euler solutions of the shoulder rotation the one inside (or
 * least outside) poise_dof_limits is written; the elbow is kept within its
 * limits by construction. The swivel is not changed to meet limits: the
 * result reports the remaining violation. */
#ifndef POISE_ARMS_H
#define POISE_ARMS_H

#include "poise/body.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct poise_arm_result {
    int reachable;                     /* 1: the wrist is on the target (target mode) */
    double distance;                   /* wrist-target distance after solving, m (0 when reached) */
    double shoulder_target;            /* shoulder-target distance, m */
    poise_vec3 shoulder, elbow, wrist; /* world joint positions of the solution */
    double limit_violation;            /* sum over the 4 written DOFs of the excess beyond
                                          their limits, rad (0 when inside) */
} poise_arm_result;

/* Reaches a world wrist target. collar = world frame of the side's collar
 * joint (the shoulder's parent) as poise_fk_compute gives it for the current
 * torso. swivel in radians. res may be NULL. */
void poise_arm_solve_target(const poise_body *body, int side, const poise_xform *collar,
                            poise_vec3 target, double swivel, poise_pose *pose,
                            poise_arm_result *res);

/* Free arm from parameters (radians): out = abduction of the upper arm away
 * from the body, forward = flexion forward, bend = elbow flexion (>= 0, clamped
 * to the elbow's range), swivel as above. res may be NULL (reachable = 1,
 * distance = 0). */
typedef struct poise_arm_free {
    double out, forward, bend, swivel;
} poise_arm_free;

void poise_arm_solve_free(const poise_body *body, int side, const poise_xform *collar,
                          const poise_arm_free *params, poise_pose *pose, poise_arm_result *res);

/* Reach geometry for the reach penalty: world shoulder position, its distance
 * to the target, the longest wrist reach (upper arm + forearm) and the
 * shortest (elbow at its flexion limit). Any output pointer may be NULL.
 * Returns the shoulder-target distance. */
double poise_arm_reach(const poise_body *body, int side, const poise_xform *collar,
                       poise_vec3 target, poise_vec3 *shoulder, double *max_reach,
                       double *min_reach);

#ifdef __cplusplus
}
#endif
#endif
