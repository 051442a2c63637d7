/* The body shape solver (paper sections 4-5): one pose of the canonical body from
 * every low-level parameter, with balance, reach constraints and gaze.
 *
 * Four zones are solved in this order each time the pose is evaluated:
 *   1. lower body (poise/lower_body.h): feet fixed, desired knees, desired pelvis
 *      X/Y/Z, balance offsets on the root ankle;
 *   2. torso (poise/torso.h): spine classes + amplitudes, twist, collars, abdomen
 *      offset;
 *   3. arms (poise/arms.h): wrist targets reached analytically, or free arms from
 *      arm-out / forward / elbow bend, both with a swivel;
 *   4. head (poise/head.h): look at the gaze point with a head/eye weight.
 * Balance (poise/balance.h): the root-ankle X/Z offsets are searched so that the
 * COM projection lands on the balance target (a single pose), or driven by the
 * section-4 feedback controller and then landed exactly (sequences).
 *
 * The torso amplitudes (sagittal, coronal, transverse, collar Y, collar Z,
 * abdomen X offset) are the optimizer's variables: objective = sum of weighted
 * penalties (poise/penalty.h) of each amplitude around its desired value (the
 * value in the parameters) plus one weighted penalty per active wrist target on
 * the shoulder-target distance. Without wrist targets the desired amplitudes are
 * optimal and the optimizer returns at once; with targets it bends the torso only
 * as far as the reach needs (direction-set search, poise/optimizer.h).
 *
 * How balance enters the reach optimisation (speed; documented in
 * docs/shape-solver.md): the lower body is held while the optimizer moves the
 * torso, then balance is re-solved exactly and the optimizer resumes from there,
 * until the shoulders stop moving (<= reach_shoulder_tol). The final pose is
 * always evaluated with the exact balance and the analytic arms, so the COM lands
 * on its target (<= balance.tol) and reachable wrists on theirs (rounding).
 *
 * Frames and units: world frame of DESIGN.md (metres, radians, Y up, the
 * character faces +Z, +X is its left, floor y = 0). All structs are plain data;
 * nothing allocates. */
#ifndef POISE_SHAPE_SOLVER_H
#define POISE_SHAPE_SOLVER_H

#include "poise/arms.h"
#include "poise/balance.h"
#include "poise/body.h"
#include "poise/error.h"
#include "poise/head.h"
#include "poise/lower_body.h"
#include "poise/optimizer.h"
#include "poise/torso.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The optimizer's variables, in this order. */
typedef enum poise_amp {
    POISE_AMP_SAGITTAL = 0, /* spine sagittal amplitude (x class weights), rad */
    POISE_AMP_CORONAL,      /* spine coronal amplitude, rad */
    POISE_AMP_TRANSVERSE,   /* spine twist, total over the 4 spine joints, rad */
    POISE_AMP_COLLAR_Y,     /* collar Y amplitude, rad */
    POISE_AMP_COLLAR_Z,     /* collar Z amplitude, rad */
    POISE_AMP_ABDOMEN_X,    /* abdomen X offset, rad */
    POISE_AMP_COUNT
} poise_amp;

/* "sagittal", "coronal", "transverse", "collar_y", "collar_z", "abdomen_x". */
const char *poise_amp_name(int amp);

/* How the optimizer may move one amplitude away from its desired value: the
 * penalty shape (poise/penalty.h; its desired value is the amplitude in the
 * parameters), its weight in the objective, and hard bounds. */
typedef struct poise_amp_term {
    double weight;    /* w_i >= 0 in obj = sum w_i f_i. Default 1. 0 = free to move */
    double width;     /* basin half-width, rad. Default 0.1: small moves that help a
                         reach are nearly free (the optimizer then stops within
                         tolerance of zero in one or two iterations) */
    double steepness; /* wall steepness (penalty 1 at width + 1/steepness), 1/rad.
                         Defaults: sagittal/coronal 0.5, transverse 1, collars and
                         abdomen offset 2.5 (amplitudes act through small weights,
                         so their natural ranges differ) */
    double asymmetry; /* (-1, 1), > 0 favours values below the desired one */
    double lo, hi;    /* bounds of the amplitude, rad. Defaults: sagittal/coronal
                         +-3, transverse +-1.6, collars +-0.6, abdomen offset +-0.8 */
    int fixed;        /* 1: held at the desired value (not optimised). Default 0 */
} poise_amp_term;

/* The reach penalty on the shoulder-target distance of an active wrist. */
typedef struct poise_reach_term {
    double weight;    /* default 10 */
    double fraction;  /* desired distance = fraction x the arm's full reach, (0, 1];
                         default 0.9: closer costs nothing (open low side); the 10%
                         margin keeps the target reachable after the final balance */
    double steepness; /* wall steepness relative to the full reach: the penalty
                         reaches 1 at (fraction + 1/steepness) x reach; default 10
                         (so 1 at full reach) */
} poise_reach_term;

/* A wrist constraint. */
typedef struct poise_reach {
    int active;        /* 1: the wrist should be at target */
    poise_vec3 target; /* world point, metres */
} poise_reach;

/* Every low-level parameter of a pose (the paper's "low level interface"). States
 * are the enums; the rest are numbers. Fill with poise_shape_params_default. */
typedef struct poise_shape_params {
    /* ---- torso: states and desired amplitudes (poise/torso.h) ---- */
    poise_torso torso;
    poise_amp_term amp[POISE_AMP_COUNT]; /* penalty shape + bounds per amplitude */

    /* ---- lower body ---- */
    poise_xform feet[2];         /* world ankle frames (default: the rest stance) */
    int dominant;                /* root foot, POISE_LEFT or POISE_RIGHT (default right) */
    double knee[2];              /* desired knee bends, rad (+ flexes), [side] */
    double pelvis[3];            /* desired pelvis X, Y, Z (poise/lower_body.h), rad */
    poise_lb_options lower_body; /* trade-off options */

    /* ---- balance ---- */
    poise_balance_target balance;      /* default FEET mode at the rest stance's own COM
                                          projection (so the zero shape vector is the
                                          neutral rest pose) */
    poise_balance_options balance_opt; /* search tolerance (default 1e-6 m), bounds */

    /* ---- arms, [side] ---- */
    poise_arm_free arm[2]; /* out, forward, bend, swivel (rad); swivel also applies
                              with a wrist target */
    poise_reach reach[2];
    poise_reach_term reach_term;

    /* ---- head ---- */
    int gaze_active;       /* 1: look at gaze_point */
    poise_vec3 gaze_point; /* world, metres */
    double head_weight;    /* [0, 1]: 0 keeps the torso's head, 1 aims it fully;
                              default 1 */
    poise_head_options head;

    /* ---- optimizer ---- */
    poise_optimizer_options opt; /* defaults here: zero_tol 1e-3, rel_tol 0.2,
                                    abs_tol 1e-4, pattern_move 1, powell 1 */
    /* Reach rounds stop when the shoulders move less than this between the held
     * and the rebalanced lower body, metres. Default 3e-3 (the reach penalty's
     * 10% margin absorbs it; the final reach is analytic); at most max_rounds
     * (default 6) rounds. */
    double reach_shoulder_tol;
    int max_rounds;
} poise_shape_params;

/* Defaults for a body: neutral rest stance, every amplitude and offset zero,
 * arms at the sides, no targets, balance at the rest COM projection. */
void poise_shape_params_default(const poise_body *body, poise_shape_params *p);

/* Validates every field: finite numbers, known classes/states/sides, penalty
 * shapes, bounds containing the desired amplitudes, head weight in [0, 1], and no
 * wrist or gaze target inside the body (the torso capsule from pelvis to neck of
 * the stance, radius 0.065 x height, or the head sphere). 0, or -1 with a message
 * naming the parameter. */
int poise_shape_params_check(const poise_body *body, const poise_shape_params *p, poise_error *err);

/* 1 when a world point lies inside the body volume used by the check above (the
 * rest pose carried onto the feet: torso capsule and head sphere), else 0;
 * depth (may be NULL) receives how far inside (m, negative outside). */
int poise_shape_point_inside_body(const poise_body *body, const poise_xform feet[2], poise_vec3 pt,
                                  double *depth);

/* Warm-start state carried between solves (caller-owned; zero it or call
 * poise_shape_state_reset for a cold start). Consecutive solves of nearby
 * parameters (intensity sweeps, clip frames) converge in fewer evaluations. */
typedef struct poise_shape_state {
    int valid;
    double amp[POISE_AMP_COUNT];   /* last solution's amplitudes */
    poise_balance_state balance;   /* last offsets + COM Jacobian */
    poise_balance_controller ctrl; /* sequence mode: the feedback controller */
    int ctrl_ready;
} poise_shape_state;

void poise_shape_state_reset(poise_shape_state *s);

/* What one solve produced. */
typedef struct poise_shape_result {
    poise_pose pose;             /* the solved pose */
    double amp[POISE_AMP_COUNT]; /* final torso amplitudes */
    poise_vec3 com;              /* world COM */
    poise_vec2 com_xz;           /* its floor projection (x, z) */
    poise_vec2 com_target_xz;    /* the balance target (x, z) */
    double com_error_m;          /* |com_xz - com_target_xz| */
    int target_inside_support;   /* the balance target lies in the support polygon */
    int inside_support;          /* the COM projection lies in the support polygon */
    double support_distance_m;   /* signed distance of the COM projection to the
                                    polygon boundary (negative inside) */
    int balance_converged;       /* com_error_m <= balance tolerance */
    double ankle_offset[2];      /* root ankle X, Z balance offsets, rad */
    double feet_drift_m;         /* largest ankle/monitor-point displacement of either
                                    foot from its input frame */
    struct {
        int active;
        poise_vec3 target, wrist;
        double error_m;           /* wrist-target distance */
        int reachable;            /* 1: reached (error ~ 0) */
        double shoulder_target_m; /* shoulder-target distance at the solution */
        double max_reach_m;       /* full arm reach */
    } reach[2];
    int gaze_active;
    double gaze_error;   /* angle between head forward (+Z) and the direction to the
                            gaze point at the solution, rad; with head_weight < 1
                            it includes the eyes' share */
    double objective;    /* final objective (exact pose) */
    int iterations;      /* optimizer iterations, summed over reach rounds */
    int rounds;          /* reach rounds (0 without wrist targets) */
    int objective_evals; /* objective evaluations */
    int pose_evals;      /* full-body evaluations (lower body ... COM) */
    int balance_evals;   /* of which made by the balance search */
    poise_opt_stop stop; /* the last optimizer run's stop reason */
    poise_lb_result lower_body;
    poise_head_result head;
    int limits_exceeded; /* DOFs outside poise_dof_limits (spine DOFs are not
                            clamped: the classes define them) */
    double solve_us;     /* wall time of the solve, microseconds */
} poise_shape_result;

/* Solves one pose. state may be NULL (cold start) or carried between calls (warm
 * start; it is updated). Returns 0 on success; -1 on invalid parameters (see
 * poise_shape_params_check) or when balance could not be found (err says why;
 * res then still holds the closest pose, with balance_converged = 0). */
int poise_shape_solve(const poise_body *body, const poise_shape_params *p, poise_shape_state *state,
                      poise_shape_result *res, poise_error *err);

/* Sequence step (restyle): the balance offsets are first advanced by the
 * section-4 feedback controller from the previous frame's COM error (state holds
 * it; initialised on the first call), then landed on the target by the direct
 * search started from the controller's offsets, so the COM still meets the target
 * every frame. Same results and errors as poise_shape_solve. */
int poise_shape_solve_step(const poise_body *body, const poise_shape_params *p,
                           poise_shape_state *state, poise_shape_result *res, poise_error *err);

/* ---- parameters by name (the low-level parameter file and reports) ---- */

/* Reads a low-level parameter file (JSON object; docs/shape-solver.md lists every
 * key) over *p (keys not given keep their value). Unknown keys, wrong types or
 * names, and invalid values are errors naming the key; JSON syntax errors give
 * "<path>:<line>:<column>: ...". */
int poise_shape_params_load(const char *path, poise_shape_params *p, poise_error *err);
/* Same from a string; name is used in messages. */
int poise_shape_params_parse(const char *text, const char *name, poise_shape_params *p,
                             poise_error *err);
/* Every parameter as a JSON object (a json_t *, new reference; declared void * to
 * keep jansson out of this header), in the schema the loader reads. NULL on
 * allocation failure. */
void *poise_shape_params_to_json(const poise_shape_params *p);

#ifdef __cplusplus
}
#endif
#endif
