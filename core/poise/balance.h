/* Balance (paper section 4): the projection of the centre of mass on the floor
 * is held at a desired point of the support polygon, actuated through the
 * root (dominant) ankle's X and Z offsets (poise_lb_input.ankle_offset_x/z):
 * the lower-body IK re-solves everything else so the other foot stays put.
 *
 * Two ways to find the offsets:
 * - poise_balance_search: a direct search for one pose (paper: "a simple
 *   search is performed to directly find the correct X and Z ankle offsets").
 *   Newton's method on the 2x2 system COM_xz(offsets) = target with a
 *   finite-difference Jacobian on a cold start, Broyden updates after each
 *   step, backtracking when a step does not reduce the error. The caller
 *   supplies a callback that evaluates the whole pose (the COM depends on the
 *   upper body too) and may keep the state (offsets + Jacobian) between
 *   solves: a warm start with a valid Jacobian usually costs 1-2 callbacks.
 * - poise_balance_controller_*: the feedback controller for sequences: each
 *   time step, the COM error of the last evaluated frame is fed back into the
 *   root ankle (world X error -> ankle Z, world Z error -> ankle X, through the
 *   foot's axes), so the offsets converge over time steps.
 *
 * Floor points are (x, z) world pairs stored in poise_vec2 as (.x = x, .y = z),
 * as poise_support_polygon does. Angles in radians, lengths in metres.
 *
 * Foot-relative target frame (u, v): for each foot take the heel and toe
 * monitor points projected on the floor. u runs from the root foot (u = 0)
 * to the free foot (u = 1) and v from the heel line (v = 0, through both
 * heels) to the toe line (v = 1, through both toes):
 *     P(u, v) = (1 - u) * lerp(heel_root, toe_root, v) + u * lerp(heel_free, toe_free, v)
 * so (0.5, v) is midway between the feet, (0, 0) the root heel, (1, 1) the free
 * toe; values outside [0, 1] extrapolate (beyond a foot, behind the heels,
 * past the toes). The ankles sit near v = 0.23 with the default feet. */
#ifndef POISE_BALANCE_H
#define POISE_BALANCE_H

#include "poise/body.h"
#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- target ---- */

/* World floor point (x, z) of foot-relative coordinates (u, v); feet are the
 * world ankle frames, root the dominant side. */
poise_vec2 poise_balance_point(const poise_body *body, const poise_xform foot[2], int root,
                               double u, double v);
/* Inverse of poise_balance_point (bilinear inverse by Newton, exact to ~1e-12
 * for non-degenerate feet). Returns 0, or -1 when the feet are degenerate
 * (coincident or parallel heel-toe lines with zero width) and u, v are left 0. */
int poise_balance_uv(const poise_body *body, const poise_xform foot[2], int root, poise_vec2 point,
                     double *u, double *v);

typedef enum poise_balance_mode {
    POISE_BALANCE_FEET = 0, /* point = P(u, v) + offset */
    POISE_BALANCE_WORLD     /* point = offset (absolute world x, z) */
} poise_balance_mode;

typedef struct poise_balance_target {
    poise_balance_mode mode;
    double u, v;       /* FEET mode (see above) */
    poise_vec2 offset; /* world (x, z) metres: added in FEET mode, absolute in WORLD */
} poise_balance_target;

poise_vec2 poise_balance_target_point(const poise_body *body, const poise_xform foot[2], int root,
                                      const poise_balance_target *target);

/* Support polygon of the feet in contact (in_contact[side] != 0), from the
 * monitor points of the given foot frames; hull holds up to 8 points. Returns
 * the vertex count. */
int poise_balance_support(const poise_body *body, const poise_xform foot[2],
                          const int in_contact[2], poise_vec2 hull[8]);
/* Signed distance of a point to that support polygon (negative inside). */
double poise_balance_support_distance(const poise_body *body, const poise_xform foot[2],
                                      const int in_contact[2], poise_vec2 point);

/* ---- direct search ---- */

/* Evaluates the full pose with root-ankle offsets offset[0] (ankle X) and
 * offset[1] (ankle Z), radians, and stores the COM floor projection. Returns 0,
 * or non-zero to abort the search (message in err if the callback has one). */
typedef int (*poise_balance_com_fn)(void *user, const double offset[2], poise_vec2 *com_xz,
                                    poise_error *err);

typedef struct poise_balance_options {
    double tol;          /* stop when |COM - target| <= tol, metres; default 1e-6 */
    int max_evals;       /* callback budget (plus at most one final re-evaluation
                            at the best point); default 24 */
    double fd_step;      /* finite-difference step, rad; default 1e-4 */
    double max_step;     /* largest Newton step (norm, rad); default 0.25 */
    double lo[2], hi[2]; /* bounds of the offsets, rad; default -0.6 .. 0.6 */
} poise_balance_options;

void poise_balance_options_default(poise_balance_options *opt);

/* Caller-held state, in/out: the offsets (warm start in, solution out) and the
 * 2x2 Jacobian d COM_xz / d offset (row-major: J[0] = dx/dox, J[1] = dx/doz,
 * J[2] = dz/dox, J[3] = dz/doz, metres per radian) with a valid flag. Zero it
 * (or call poise_balance_state_reset) for a cold start. */
typedef struct poise_balance_state {
    double offset[2];
    double J[4];
    int J_valid;
} poise_balance_state;

void poise_balance_state_reset(poise_balance_state *state);

typedef struct poise_balance_result {
    int evals;      /* callback calls made */
    int iterations; /* Newton/Broyden steps taken */
    double error;   /* |COM - target| at the returned offsets, metres */
    poise_vec2 com; /* COM projection at the returned offsets */
    int converged;  /* error <= tol */
    int at_bound;   /* an offset sits at lo/hi */
} poise_balance_result;

/* Finds offsets putting the COM projection on target. On return state->offset
 * holds the best offsets found, and the most recent callback call was made
 * with exactly those offsets (so the caller's last evaluated pose is the
 * answer). Returns 0 when converged; -1 when the target was not reached within
 * the bounds or the budget (err says which and by how much; the closest result
 * is kept) or when the callback failed. res may be NULL. */
int poise_balance_search(const poise_balance_options *opt, poise_vec2 target,
                         poise_balance_com_fn com_fn, void *user, poise_balance_state *state,
                         poise_balance_result *res, poise_error *err);

/* ---- feedback controller (sequences) ---- */

typedef struct poise_balance_controller {
    double gain;         /* fraction of the predicted correction applied per
                            step, (0, 1]; default 0.5. Higher converges faster
                            but overshoots if the Jacobian is off */
    double J[4];         /* Jacobian used to map the error (as poise_balance_state) */
    double offset[2];    /* current offsets (ankle X, Z), rad */
    double lo[2], hi[2]; /* bounds, rad */
} poise_balance_controller;

/* Initialises the controller at offsets (0, 0) with an approximate Jacobian
 * from the geometry: the body above the root ankle tips about it, so the COM
 * moves by com_height * angle along the root foot's -Z (ankle X) and +X (ankle
 * Z) horizontal axes. com_height: COM height above the root ankle (metres; the
 * rest COM height minus the ankle height is a fine value). */
void poise_balance_controller_init(poise_balance_controller *ctrl, const poise_xform *root_foot,
                                   double com_height);

/* One time step: com is the COM projection measured with the current offsets,
 * target the desired point. Updates ctrl->offset (offset += gain * J^-1 *
 * (target - com), clamped to the bounds) and copies it to offset_out. The
 * offsets converge geometrically (factor about 1 - gain per step) for a still
 * target. */
void poise_balance_controller_step(poise_balance_controller *ctrl, poise_vec2 target,
                                   poise_vec2 com, double offset_out[2]);

#ifdef __cplusplus
}
#endif
#endif
