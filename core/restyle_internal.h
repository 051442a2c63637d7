/* Internals shared by core/restyle*.c (not installed; not part of the API). */
#ifndef POISE_RESTYLE_INTERNAL_H
#define POISE_RESTYLE_INTERNAL_H

#include <stdio.h>

#include "poise/optimizer.h"
#include "poise/penalty.h"
#include "poise/restyle.h"
#include "poise/shape_solver.h"

#define RS_MAX_REACH POISE_EDIT_MAX_REACH
/* Half-width of the cross-fade across a support switch, frames. */
#define RS_SWITCH_HALF 4
#define RS_MAX_GAZE (POISE_EDIT_MAX_GAZE + POISE_EDIT_MAX_LAYERS)
/* Reach with torso help: at most this many bend/balance rounds per frame, which
 * stop when the balanced shoulders are within this distance (m) of where the
 * bend with the lower body held put them. 0.05 mm: with 0.2 mm the bend's
 * frame-to-frame scatter showed as shoulder pops on guide_normal (the arm takes
 * up every torso wobble to keep the wrist on the target); the reach penalty's
 * margin (10 % of the arm) absorbs the residual and the final arm solve is
 * exact. 2-4 rounds per bending frame. */
#define RS_REACH_ROUNDS 6
#define RS_REACH_SHOULDER_TOL 5e-5

typedef struct rs_reach {
    int side;
    poise_vec3 target;
    double weight, swivel;
} rs_reach;

typedef struct rs_gaze {
    poise_vec3 point;
    double weight;
} rs_gaze;

/* What the edit asks of one frame, on top of the base pose. */
typedef struct rs_frame {
    int active;
    double dang[POISE_ANGLE_COUNT]; /* added to the base angles (torso, arms) */
    double pelvis[3], knee[2];      /* added to the read-back lower body */
    poise_vec2 shift;               /* world (x, z) COM target shift, m (shift_x/z and
                                       balance_u/v of the layers) */
    double swivel[2];
    int nreach;
    rs_reach reach[RS_MAX_REACH];
    int ngaze;
    rs_gaze gaze[RS_MAX_GAZE];
} rs_frame;

/* Exaggeration read-back of one frame: parameter minus reference, as offsets. */
typedef struct rs_readback {
    double dang[POISE_ANGLE_COUNT]; /* explained torso DOFs minus the reference's */
    double pelvis[3], knee[2];
    poise_vec2 com_shift; /* world (x, z): COM offset from the support centre minus ref */
    double swivel[2];
} rs_readback;

/* ---- reach with torso help (core/restyle_reach.c) ----
 * The shape solver's optimisation (poise/shape_solver.h) over torso amplitude
 * offsets (poise_amp order) added to a frame's composed pose: amplitude
 * penalties around 0 + a reach penalty per reaching wrist on the
 * shoulder-target distance, with the lower body held; restyle.c alternates it
 * with the balance search until the shoulders stop moving. */
typedef struct rs_torso_help {
    double basis[POISE_AMP_COUNT][POISE_ANGLE_COUNT]; /* DOF offsets of a unit amplitude */
    int ndof, dof[POISE_ANGLE_COUNT];                 /* the angles some amplitude moves */
    poise_penalty amp_pen[POISE_AMP_COUNT];
    double amp_weight[POISE_AMP_COUNT];
    double lo[POISE_AMP_COUNT], hi[POISE_AMP_COUNT];
    int fixed[POISE_AMP_COUNT];
    poise_penalty reach_pen[2]; /* [side], on the shoulder-target distance, m */
    double reach_weight;
    double max_reach[2]; /* full arm reach, shoulder to wrist, m */
    poise_optimizer_options opt;
} rs_torso_help;

typedef struct rs_ctx {
    const poise_body *body;
    const poise_pose *base;
    int n;
    double frame_time;
    const poise_edit *edit;
    poise_restyle_options opt;
    const poise_contacts *contacts;
    poise_vec2 *base_com;  /* [frame] captured COM (x, z) */
    rs_readback *readback; /* [frame], NULL without exaggeration */
    int *switch_at;        /* [frame] support-switch cross-fade (see restyle.c) */
    double *contact_w;     /* [frame * 2 + side] smoothed contact weight (rs_contact_weights) */
    double *support_w;     /* [frame] smoothed weight of the right foot as support */
    rs_torso_help help;    /* reach with torso help (edits with reaches) */
} rs_ctx;

/* Warm start carried from frame to frame. */
typedef struct rs_warm {
    int valid, root;
    double delta[2]; /* solution offsets minus the base's read-back offsets */
    double J[4];
    double amp[POISE_AMP_COUNT]; /* last reach frame's torso-help amplitudes */
    int amp_valid;
    long evals;
} rs_warm;

/* One frame's problem: the held pose (root frame and legs as last evaluated;
 * its torso DOFs are rewritten from upper0 + the amplitudes), the reaches.
 * Set it up with rs_reach_hold; the objective caches what a coordinate step
 * leaves unchanged (the coordinate search moves one amplitude at a time). */
typedef struct rs_reach_problem {
    const poise_body *body;
    const rs_torso_help *help;
    const double *upper0; /* composed angles before the bend (POISE_ANGLE_COUNT) */
    int nreach;
    int side[RS_MAX_REACH];
    poise_vec3 target[RS_MAX_REACH];       /* the reach target, world */
    double weight[RS_MAX_REACH];           /* blend weight (0, 1] */
    poise_vec3 wrist_local[RS_MAX_REACH];  /* the composed arm's wrist, collar frame */
    poise_penalty reach_pen[RS_MAX_REACH]; /* rs_reach_hold: the help's, free up to
                                              rs_reach_free_distance */
    int evals, iterations;
    /* cache (rs_reach_hold resets it) */
    poise_pose work; /* the held pose with the cached amplitudes' torso DOFs */
    int cached;
    double amp[POISE_AMP_COUNT], pen[POISE_AMP_COUNT];
    poise_xform chest;        /* world */
    poise_quat collar_rot[2]; /* local, [side] */
} rs_reach_problem;

/* Holds the lower body (and root frame) of pose for the next optimisation;
 * sets up the reach penalties (the reaches must be filled in). */
void rs_reach_hold(rs_reach_problem *p, const poise_pose *pose);
/* Shoulder-target distance a reach may have without bending: the penalty's
 * fraction f of the arm at full weight, but never less than the composed arm's
 * own extension blended out by the weight, max(f R, (1 - w) d0 + w f R) - a
 * straight hanging arm (d0 ~ R) must not bend the torso as a reach blends in. */
double rs_reach_free_distance(const rs_reach_problem *p, int r);

void rs_torso_help_init(const poise_body *body, rs_torso_help *h);
/* pose->angle[i] = upper0[i] + sum amp[a] basis[a][i] for the angles some
 * amplitude moves; the others are left as they are. */
void rs_torso_apply_amp(const rs_torso_help *h, const double *upper0, const double *amp,
                        poise_pose *pose);
/* Shoulders and (blended) wrist targets of each reach for the amplitudes. */
void rs_reach_chain(rs_reach_problem *p, const double *amp, poise_vec3 shoulder[],
                    poise_vec3 target[]);
double rs_reach_objective(const double *amp, void *user);
/* Minimises the objective from amp (warm start in, minimiser out); no bend when
 * every target is within the free range at no bend. 0, or -1 from the optimizer. */
int rs_reach_optimize(rs_reach_problem *p, double *amp);

/* Smoothed contact weight of each foot: the planted flag averaged over
 * +-RS_CONTACT_HALF_S seconds with a raised-cosine (Hann) kernel, in [0, 1].
 * Whatever follows the contacts (knee exaggeration, the support centre, the
 * lower-body trade-off) uses it, so nothing jumps when a foot lands or lifts: the
 * kernel's ends are flat, so the ramps are smooth to the second derivative (a box
 * average has corners, and each corner is an acceleration spike in the pelvis).
 * w: 2 * contacts->nframes values. */
#define RS_CONTACT_HALF_S 0.2
void rs_contact_weights(const poise_contacts *ct, double frame_time, double *w);
/* The support foot smoothed the same way: w[f] = weight of the right foot. */
void rs_support_weights(const poise_contacts *ct, double frame_time, double *w);

int rs_edit_check(const poise_edit *e, poise_error *err);
poise_vec3 rs_point(const poise_point *p, const poise_fk *base_fk, int frame);
void rs_heading(const poise_pose *pose, poise_vec3 *ex, poise_vec3 *ez);
void rs_arm_local(const poise_body *b, const poise_pose *pose, int side, poise_vec3 *wrist,
                  double *swivel);
/* Fills c->readback (n entries, allocated by the caller) and the stats;
 * -1 on allocation failure. */
int rs_readback_compute(rs_ctx *c, poise_readback_stats *stats);
/* Report figures of a finished restyle. */
void rs_metrics(const rs_ctx *c, poise_restyle_result *res);

#endif
