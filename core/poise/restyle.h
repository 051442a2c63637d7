/* Restyle: layering shape sets, balance shifts, reach and gaze over the frames of
 * a fitted clip (DESIGN.md "Restyle"; paper sections 4-7).
 *
 * Per frame f the fitted pose is the base and the edit adds to it:
 *  - layers: a shape set (poise/shape_set.h) at intensity i(t), or a fixed vector
 *    of low-level parameters scaled by i(t). Their shape vectors give offsets:
 *    spine amplitudes through the layer's own shape classes (added to the spine
 *    DOFs), collar amplitudes (collar DOFs), pelvis X/Y/Z and knee bends (added to
 *    the lower body read back from the base pose, poise_lower_body_read), arm
 *    out/forward/elbow (shoulder and elbow DOFs), elbow swivel (a turn of the arm
 *    about the shoulder-wrist axis), balance shifts (below) and the set's gaze at
 *    its object;
 *  - balance: the COM floor projection is held on the captured COM path plus the
 *    layers' shift (balance_u/v in the feet frame, shift_x/z in the character
 *    frame), found by the direct search (poise/balance.h) on the support foot's
 *    ankle, the support foot coming from contact detection (poise/contacts.h);
 *    both feet stay exactly where the capture put them (the lower-body IK holds
 *    the foot frames);
 *  - reach: a wrist goes to a target (a fixed point, a joint of the clip or a
 *    per-frame track) over a frame range with eased blends; during the blend the
 *    wrist target slides from where the base arm put the wrist to the target, with
 *    the elbow swivel of the base arm, so the blend starts exactly at the base
 *    pose; when the arm alone falls short the torso bends just enough to help
 *    (the shape solver's optimisation over torso amplitude offsets, see
 *    poise_restyle_options.reach_torso);
 *  - gaze: the head turns toward a target with weight w(t) * weight.
 * Each frame's balance search is warm-started from the last frame's solution
 * (offsets relative to the base and the Jacobian), so consecutive frames move
 * together and nothing pops. Frames the edit leaves untouched (every intensity
 * and blend weight 0, no exaggeration) are the base pose exactly.
 *
 * Exaggeration (DESIGN.md): each base pose is read back into the solver's
 * parameters - spine sagittal amplitude (class fitted over the clip) and abdomen
 * offset, coronal amplitude, twist, collar Y/Z (aligned and opposed parts),
 * pelvis X and Z, knee bends, the COM offset from the support centre (character
 * heading frame) and the elbow swivels - against the canonical neutral stance
 * (all zero, COM over the support centre of the neutral stance) or the clip's
 * mean. Scaling by K moves every parameter to ref + K (param - ref); the part of
 * each DOF the parameters do not explain (the residual) is kept, and the pose is
 * re-solved with balance and contacts held. Pelvis Y is not scaled (a moving clip
 * has no neutral heading); knees and the COM offset are scaled by the smoothed
 * double-support weight; the read-back is smoothed over time (50 ms Gaussian) so
 * the source's own frame-to-frame spikes are not multiplied by K.
 *
 * Frames: the world frame of DESIGN.md (metres, radians, Y up). Times are frame
 * numbers (double, 0-based) in this API; the edit file may give seconds
 * (poise/edit.h converts). Nothing prints; failures return non-zero with err. */
#ifndef POISE_RESTYLE_H
#define POISE_RESTYLE_H

#include "poise/balance.h"
#include "poise/body.h"
#include "poise/clip.h"
#include "poise/contacts.h"
#include "poise/error.h"
#include "poise/head.h"
#include "poise/lower_body.h"
#include "poise/shape_set.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- curves over time ---- */

/* How a curve goes from one key to the next. */
typedef enum poise_ease {
    POISE_EASE_IN_OUT = 0, /* 3u^2 - 2u^3 (default: the paper's ease-in/ease-out) */
    POISE_EASE_LINEAR,     /* u */
    POISE_EASE_IN,         /* u^2: slow start */
    POISE_EASE_OUT,        /* 1 - (1 - u)^2: slow finish */
    POISE_EASE_HOLD        /* the key's value until the next key (a step) */
} poise_ease;

/* "ease-in-out", "linear", "ease-in", "ease-out", "hold". */
const char *poise_ease_name(poise_ease e);
int poise_ease_from_name(const char *name); /* -1 if unknown */

#define POISE_CURVE_MAX_KEYS 64

typedef struct poise_curve_key {
    double at;       /* frame (double) */
    double value;    /* curve value at the key */
    poise_ease ease; /* shape from this key to the next */
} poise_curve_key;

/* A piecewise curve; before the first key it is the first value, after the last
 * the last value. nkeys = 0 is the constant 0; keys strictly increasing in at. */
typedef struct poise_curve {
    int nkeys;
    poise_curve_key key[POISE_CURVE_MAX_KEYS];
} poise_curve;

/* A constant curve (one key). */
void poise_curve_constant(poise_curve *c, double value);
double poise_curve_eval(const poise_curve *c, double frame);
/* 0, or -1 naming the first key that is not after its predecessor or not finite. */
int poise_curve_check(const poise_curve *c, poise_error *err);
/* 1 when the curve changes value over (frame - 1, frame + 1): a blend window. */
int poise_curve_moving(const poise_curve *c, double frame);

/* A weight window: 0 before first - blend_in, eased up to 1 at first, 1 until
 * last, eased down to 0 at last + blend_out (frames; blends >= 0). */
typedef struct poise_window {
    double first, last;
    double blend_in, blend_out;
    poise_ease ease; /* shape of both blends; default ease-in-out */
} poise_window;

double poise_window_weight(const poise_window *w, double frame);

/* ---- targets ---- */

typedef enum poise_point_kind {
    POISE_POINT_FIXED = 0, /* a world point */
    POISE_POINT_JOINT,     /* a canonical joint or end site of the base pose at each
                              frame (poise_rigmap target index: joints, then end
                              sites) */
    POISE_POINT_TRACK      /* per-frame world points supplied by the caller (e.g. a
                              source joint of a foreign rig) */
} poise_point_kind;

typedef struct poise_point {
    poise_point_kind kind;
    poise_vec3 fixed;        /* FIXED: world point, m */
    int target;              /* JOINT: joints 0..18, end sites 19..23 */
    const poise_vec3 *track; /* TRACK: nframes world points (caller-owned, must
                                outlive the restyle call) */
    poise_vec3 offset;       /* added to the point (world, m); default 0 */
} poise_point;

/* ---- the edit ---- */

typedef enum poise_layer_kind { POISE_LAYER_SET = 0, POISE_LAYER_PARAMS } poise_layer_kind;

typedef struct poise_layer {
    poise_layer_kind kind;
    poise_shape_set set;       /* SET: evaluated at i(t) (within its intensity range) */
    poise_shape_vector params; /* PARAMS: v * i(t); its states (spine classes, collar
                                  states; -1 = large-c for spine planes, aligned for
                                  collars) */
    poise_curve intensity;     /* i(t) */
    int has_object;            /* object for the set (else the set's default) */
    poise_point object;
} poise_layer;

typedef struct poise_reach_edit {
    int side;            /* POISE_LEFT / POISE_RIGHT wrist */
    poise_point target;  /* where the wrist goes */
    poise_window window; /* when */
    double swivel;       /* extra elbow swivel while reaching, rad (default 0) */
} poise_reach_edit;

typedef struct poise_gaze_edit {
    poise_point target;
    poise_window window;
    double weight; /* head/eye weight at full blend, [0, 1]; default 1 */
} poise_gaze_edit;

#define POISE_EDIT_MAX_LAYERS 16
#define POISE_EDIT_MAX_REACH 8
#define POISE_EDIT_MAX_GAZE 8

/* Everything an edit asks for (plain data; poise/edit.h reads it from JSON). */
typedef struct poise_edit {
    int nlayers;
    poise_layer layer[POISE_EDIT_MAX_LAYERS];
    int nreach;
    poise_reach_edit reach[POISE_EDIT_MAX_REACH];
    int ngaze;
    poise_gaze_edit gaze[POISE_EDIT_MAX_GAZE];
    double exaggerate; /* K; 1 = none */
    int about_mean;    /* exaggeration reference: 0 = neutral stance, 1 = clip mean */
} poise_edit;

/* Empty edit: no layers or constraints, exaggerate 1. */
void poise_edit_init(poise_edit *e);

/* ---- options and results ---- */

typedef struct poise_restyle_options {
    poise_contact_options contacts; /* foot contact detection */
    poise_balance_options balance;  /* COM search: tol default 1e-5 m, max_evals 24 */
    poise_lb_options lower_body;    /* lower-body IK trade-offs (defaults) */
    /* 1 (default): the lower-body trade-off follows the free (non-root) foot's
     * contact. While it is planted the legs are a closed chain: holding both
     * knees at their requests and the COM on its target leaves only the pelvis
     * to give, and it tilts (tens of degrees on a posture restyle of a
     * wide-stance CMU frame) and jumps between branches. So the free knee gives
     * instead: POISE_LB_BLEND with knee_weight = 1 - the free foot's smoothed
     * contact weight (a swinging leg keeps its knee exactly, paper default; a
     * planted one takes the length its hip-ankle distance asks). 0:
     * lower_body.tradeoff as given on every frame. */
    int planted_tradeoff;
    /* 1 (default): reaches bend the torso when the arm alone falls short - the
     * shape solver's optimisation (poise/shape_solver.h: amplitude penalties and
     * a reach penalty on the shoulder-target distance, its default shapes and
     * weights) over torso amplitude offsets on top of the composed pose, so the
     * torso bends only as far as the reach needs. 0: the arm alone. */
    int reach_torso;
    poise_head_options head; /* gaze split between neck and head */
    /* 1: solve every frame, even those the edit leaves untouched (tests use it to
     * prove the composition is the identity at zero). Default 0: copied exactly. */
    int force_solve;
    /* Accelerations (pop metric): a joint pops on a frame when its angular
     * acceleration exceeds pop_factor x the source's 99th percentile for that
     * joint (floored at pop_floor rad/s^2), outside blend windows. Defaults 2, 1. */
    double pop_factor, pop_floor;
} poise_restyle_options;

void poise_restyle_options_default(poise_restyle_options *opt);

/* Exaggeration read-back of the clip (what the parameters explain). */
typedef struct poise_readback_stats {
    int sagittal_class, coronal_class; /* classes fitted over the clip */
    double residual_rms_deg;           /* RMS over frames and torso DOFs (spine XYZ, collar YZ)
                                          of the part the parameters do not explain */
    double residual_max_deg;           /* largest single DOF residual */
    double explained;                  /* 1 - sum residual^2 / sum (dof - ref)^2 over the torso
                                          DOFs (1 = fully explained) */
    double lower_body_error_mm;        /* largest joint displacement when the read-back
                                          lower body is solved again (should be ~0) */
} poise_readback_stats;

typedef struct poise_restyle_result {
    int nframes;
    double frame_time;
    poise_pose *poses;            /* nframes restyled poses (owned) */
    unsigned char *touched;       /* [frame]: 1 when the edit changed the frame */
    unsigned char *blending;      /* [frame]: 1 inside a blend window (pop check skipped) */
    poise_contacts contacts;      /* detected on the base clip (owned) */
    poise_vec2 *com_target;       /* [frame] COM target (x, z) */
    poise_vec2 *com;              /* [frame] achieved COM projection */
    unsigned char *target_inside; /* [frame] target inside the support polygon of the
                                     planted feet */
    double *reach_error;          /* [frame * 2 + side]: wrist-target distance while that
                                     side's reach weight is 1, else NAN */
    /* Report figures (issue 7 report keys). */
    double foot_slide_max_mm;        /* max over contact phases of (our slide - the
                                        source's slide) */
    double foot_slide_source_max_mm; /* the source's own largest phase slide */
    double com_error_max_m;          /* max |COM - target| where the target is inside */
    double reach_error_max_m;        /* max over full-weight reach frames (0 if none) */
    double gaze_error_max_deg;       /* max over full-weight gaze frames */
    int pops;                        /* frames (outside blend windows) where some joint's
                                        acceleration is above the bound and above 1.25 x
                                        the source's own at that frame */
    int source_pops;                 /* frames where the source itself exceeds the bound */
    double accel_ratio_max;          /* max over checked frames and joints of
                                        accel / bound */
    int balance_failures;            /* frames whose balance search did not converge */
    double balance_evals_mean;       /* pose evaluations per solved frame */
    int reach_frames;                /* frames solved with a reach (torso help) */
    double reach_evals_mean;         /* torso-help objective evaluations per such frame */
    int frames_solved;
    double time_s; /* wall time of the restyle (not the fit) */
    int has_readback;
    poise_readback_stats readback;
} poise_restyle_result;

/* Restyles n poses of `body` (the fitted clip, frame_time seconds apart) with the
 * edit. Validates the edit first: curves in order, set intensities within each
 * set's range, sides, targets (joint indices), weights; err names the item
 * ("layer 2 (posture): intensity 1.8 at key 3 outside [-1.5, 1.5]"). Fails also
 * on allocation failure. On failure *res is empty. */
int poise_restyle(const poise_body *body, const poise_pose *poses, int n, double frame_time,
                  const poise_edit *edit, const poise_restyle_options *opt,
                  poise_restyle_result *res, poise_error *err);

void poise_restyle_result_free(poise_restyle_result *res);

/* ---- measurements (also used by tests and reports) ---- */

/* Trunk flexion of a pose, degrees: the angle of the pelvis->neck line from
 * vertical in the pelvis's sagittal plane (positive leaning forward). */
double poise_trunk_flexion_deg(const poise_body *body, const poise_pose *pose);

/* Frame-to-frame angular acceleration of joint j at frame f (1 <= f <= n - 2),
 * rad/s^2: |w(f+1/2) - w(f-1/2)| / dt^2 with w the rotation vector of the local
 * rotation change between consecutive frames (pelvis: its world rotation). */
double poise_joint_accel(const poise_pose *poses, int n, int f, int joint, double frame_time);

/* ---- clips (core/restyle_clip.c) ---- */

/* Canonical-rig clip detection: 1 when every canonical joint name is present with
 * the canonical parent, filling map[j] with the clip joint index (end sites: the
 * End Site below head, wrists and ankles, or -1), 0 otherwise. */
int poise_restyle_canonical_map(const poise_clip *clip,
                                int map[POISE_JOINT_COUNT + POISE_END_COUNT]);

/* Body (offsets verbatim, metres) and poses of a canonical-rig clip (map from
 * poise_restyle_canonical_map); rotations are projected onto each joint's DOFs.
 * poses has clip->nframes entries. */
int poise_restyle_canonical_read(const poise_clip *clip, const int *map, poise_body *body,
                                 poise_pose *poses, poise_error *err);

/* Writes poses as a canonical-rig clip (pelvis 6 channels Xpos Ypos Zpos Zrot
 * Xrot Yrot, every other joint Zrot Xrot Yrot; centimetres). */
int poise_restyle_canonical_clip(const poise_body *body, const poise_pose *poses, int n,
                                 double frame_time, poise_clip *clip, poise_error *err);

/* Transfers the edit onto the source rig: dst = a copy of src in which, on every
 * frame, each source joint map[j] of a canonical joint j whose local DOFs differ
 * between base[f] and edited[f] gets the world rotation change of segment j
 * (its new world rotation = (W'_j W_j^-1) * its old one) and the pelvis's source
 * joint also the translation change (through the nearest joint at or above it
 * with position channels). Every other channel keeps the source's value exactly
 * (frames the edit did not touch are copied). Joints written must have three
 * rotation channels. map: canonical joint -> src joint index or -1 (rigmap
 * source[] of the joints). */
int poise_restyle_transfer(const poise_clip *src, const int *map, const poise_body *body,
                           const poise_pose *base, const poise_pose *edited, int n, poise_clip *dst,
                           poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
