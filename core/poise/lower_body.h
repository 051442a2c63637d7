/* Lower body, analytic (paper section 5.1 and the appendix "Lower Body IK
 * Algorithm"): both feet fixed in position and orientation, desired knee
 * angles, balance offsets on the root (dominant) ankle, desired pelvis X/Y/Z.
 * Writes the root position and orientation and the hip, knee and ankle DOFs of
 * a pose; every other DOF is left untouched. Allocation-free, no failure
 * modes beyond the reported flags (the result is always a valid pose).
 *
 * Algorithm (docs/analytic-ik.md has the derivation):
 * 1. Root leg. The root knee takes its desired angle exactly. The root ankle
 *    angles are the neutral ankle angles (those that put the root hip straight
 *    above the ankle along the foot's +Y, see poise_lower_body_neutral_ankle)
 *    plus the balance offsets; with the foot frame fixed this places the shank,
 *    the thigh and the root hip centre.
 * 2. Free hip. It lies on the circle of valid locations: distance B (hip
 *    width) from the root hip and C (free leg length at the free knee angle)
 *    from the free ankle. The desired pelvis Y/Z rotations applied to the hip
 *    vector give a ray from the root hip; it is intersected with the circle's
 *    plane (or, when it lies in or near the plane, its end point is projected
 *    onto the plane), and the point is moved to the closest point on the
 *    circle.
 * 3. Pelvis. Its X axis follows the hip vector; the twist about it (pelvis X)
 *    is taken from the desired pelvis up vector projected perpendicular to the
 *    hip vector (the appendix's "view matrix" construction).
 * 4. Hips. Each thigh's world orientation is known from its leg (built up
 *    from the fixed foot through the ankle and knee), so each 3-DOF hip is
 *    pelvis^-1 * thigh, exactly: the free hip's twist about the thigh is the
 *    one that lands the shin and foot, and both foot frames are reproduced
 *    exactly (position to rounding, orientation within the ankle's 2 DOFs).
 *
 * Pelvis angles (radians) are not the BVH root Euler angles: they are
 * measured from the ankle-line frame A (X along the horizontal line from the
 * right ankle to the left ankle, Y world up, Z = X x Y, the facing direction)
 * and compose as  pelvis = A * Ry(y) * Rz(z) * Rx(x): Y turns the pelvis,
 * Z tilts it sideways about the forward axis (positive raises the left hip
 * and drops the right), X tilts it about the hip axis (positive flexes
 * forward: the front of the pelvis tips down). With this
 * order Y and Z alone set the hip vector and X alone its twist, which is
 * exactly how the appendix uses them. */
#ifndef POISE_LOWER_BODY_H
#define POISE_LOWER_BODY_H

#include "poise/body.h"

#ifdef __cplusplus
extern "C" {
#endif

/* How the unreachable part of the request is traded off (paper appendix:
 * "the animator can specify how these constraints are to be traded off"). The
 * root knee is always exact. */
typedef enum poise_lb_tradeoff {
    /* Paper default: the free knee angle is exact (unless the free ankle is out
     * of reach at that angle) and the pelvis orientation error is minimised. */
    POISE_LB_KNEES_EXACT = 0,
    /* The pelvis Y/Z (hence the free hip) is exact and the free knee gives:
     * its angle follows from the hip-ankle distance. Falls back to the circle
     * when that distance is outside the leg's range. */
    POISE_LB_PELVIS_EXACT,
    /* A blend: free leg length C = knee_weight * C(knee) + (1 - knee_weight) *
     * C(pelvis exact), then as KNEES_EXACT with that length. knee_weight = 1 is
     * the paper default, 0 is PELVIS_EXACT. */
    POISE_LB_BLEND
} poise_lb_tradeoff;

/* Options: fill with poise_lower_body_options_default and change fields. */
typedef struct poise_lb_options {
    poise_lb_tradeoff tradeoff; /* default POISE_LB_KNEES_EXACT */
    double knee_weight;         /* BLEND only, in [0, 1]; default 1 */
    /* The intersection of the hip ray with the circle's plane is replaced by
     * the projection of the ray's end point when the ray makes less than this
     * angle with the plane or points away from it (radians; default 5 deg).
     * Both give the same free hip once moved onto the circle (for a ray
     * pointing toward the plane), so the switch is continuous; the flag in the
     * result says which branch ran. */
    double fallback_angle;
    /* 0 (default): pelvis Y is relative to the ankle line (paper). 1: relative
     * to the world (A = identity). */
    int pelvis_yaw_world;
} poise_lb_options;

void poise_lower_body_options_default(poise_lb_options *opt);

/* Input. Frames are world frames of the ankle joints (the foot: position =
 * ankle joint centre, rotation = the ankle joint's world orientation, identity
 * in the rest pose). Angles in radians. */
typedef struct poise_lb_input {
    poise_xform foot[2];                 /* [POISE_LEFT], [POISE_RIGHT] */
    double knee[2];                      /* desired knee X angles (positive flexes), [side] */
    int root;                            /* dominant foot: POISE_LEFT or POISE_RIGHT */
    double ankle_offset_x;               /* balance offset added to the root ankle X (positive
                                            tips the leg backward over the foot) */
    double ankle_offset_z;               /* balance offset added to the root ankle Z (positive
                                            tips the leg toward the foot's +X) */
    double pelvis_x, pelvis_y, pelvis_z; /* desired pelvis angles (see above) */
} poise_lb_input;

/* What was achieved. */
typedef struct poise_lb_result {
    double pelvis_error;       /* angle (rad) between the achieved and desired
                                  pelvis orientation */
    double pelvis_achieved[3]; /* achieved pelvis X, Y, Z in the same convention */
    int fallback_used;         /* 1: projection instead of intersection */
    int free_knee_changed;     /* 1: the free knee differs from its request (free
                                  ankle out of reach at that angle, or the
                                  tradeoff let it give) */
    double free_knee;          /* the free knee angle used (rad) */
    double free_reach_error;   /* m: 0 when the free ankle is reached; otherwise
                                  the distance by which it is missed (the free
                                  foot is then off by this much, its orientation
                                  kept) */
    int ankle_clamped;         /* 1: the free ankle Z could not turn the leg far
                                  enough sideways (foot frame not exact) */
    int limits_exceeded;       /* number of written DOFs outside poise_dof_limits */
} poise_lb_result;

/* Solves the lower body and writes root_pos, root_rot and the hip (X/Y/Z),
 * knee (X) and ankle (X/Z) DOFs of both legs into pose. res may be NULL. */
void poise_lower_body_solve(const poise_body *body, const poise_lb_input *in,
                            const poise_lb_options *opt, poise_pose *pose, poise_lb_result *res);

/* Neutral root-ankle angles for a knee angle: ankle Z = 0 and the ankle X that
 * puts the hip centre on the foot's +Y axis above the ankle (negative, a
 * dorsiflexion, for a bent knee). The balance offsets are added to these. */
void poise_lower_body_neutral_ankle(const poise_body *body, int side, double knee, double *ankle_x,
                                    double *ankle_z);

/* Ankle-to-hip distance of a leg at a knee angle (law of cosines over thigh and
 * shank), metres. */
double poise_leg_length(const poise_body *body, int side, double knee);

/* Knee angle (>= 0) giving an ankle-to-hip distance; clamped to the leg's
 * range [length at the knee's upper limit, length straight]. */
double poise_leg_knee_for_length(const poise_body *body, int side, double length);

/* The feet of a pose: world ankle frames from forward kinematics (the rest
 * pose gives the neutral stance). */
void poise_lower_body_feet(const poise_body *body, const poise_pose *pose, poise_xform foot[2]);

/* Fills an input that reproduces a pose's lower body: feet and knees from the
 * pose, root side as given, pelvis angles and root ankle offsets read back.
 * Solving it returns the same lower body (exaggeration reads poses back). */
void poise_lower_body_read(const poise_body *body, const poise_pose *pose, int root,
                           const poise_lb_options *opt, poise_lb_input *in);

#ifdef __cplusplus
}
#endif
#endif
