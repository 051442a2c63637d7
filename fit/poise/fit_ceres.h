/* The Ceres bridge: every Ceres problem poise solves, behind plain C. No Ceres or
 * Eigen type crosses this header, and Ceres/glog print nothing. */
#ifndef POISE_FIT_CERES_H
#define POISE_FIT_CERES_H

#include "poise/body.h"
#include "poise/error.h"
#include "poise/math.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What a solve did. */
typedef struct poise_ceres_summary {
    int iterations;      /* minimizer iterations */
    double initial_cost; /* 0.5 * sum of squared residuals, before */
    double final_cost;   /* after */
    double time_s;       /* wall time of the solve */
    int converged;       /* 1 if Ceres reported convergence */
} poise_ceres_summary;

/* Rigid alignment: the transform T minimising sum_i w_i |T(src_i) - dst_i|^2 (w
 * may be NULL for all ones), solved as a Ceres problem on a quaternion manifold,
 * started from *T (identity is fine for moderate rotations). n >= 3 points not all
 * collinear. 0 on success; summary may be NULL. */
int poise_ceres_rigid_align(const poise_vec3 *src, const poise_vec3 *dst, const double *w, int n,
                            poise_xform *T, poise_ceres_summary *summary, poise_error *err);

/* ---- marker fits on the canonical body (fit/markers_ceres.cc) ----
 *
 * A marker is a point rigidly attached to a canonical joint's frame: its world
 * position is X_joint(pose) * (local + offset). Per-frame parameters are the 48
 * DOFs of poise/body.h, except that the root orientation is solved as a rotation
 * vector r on the left of the starting orientation q0 (root_rot = exp(r) q0,
 * re-centred at every call), so the Jacobian columns of poise_fk_jacobian (a
 * left perturbation at zero) times the SO(3) left Jacobian of r are exact. The
 * Jacobians are analytic (poise_fk_jacobian), not automatic differentiation.
 * Joint angles are kept within poise_dof_limits (a starting pose outside them is
 * clamped first); the minimizer is Levenberg-Marquardt (trust region). */

typedef struct poise_ceres_marker {
    int joint;        /* poise_joint whose frame carries the marker */
    poise_vec3 local; /* nominal position in that frame, metres */
} poise_ceres_marker;

/* Solver settings shared by the marker fits. */
typedef struct poise_ceres_options {
    int max_iterations;         /* minimizer iteration cap (default 20) */
    double function_tolerance;  /* relative cost change to stop (default 1e-8) */
    double gradient_tolerance;  /* default 1e-12 */
    double parameter_tolerance; /* relative step to stop (default 1e-8) */
    /* Weight of a prior holding each joint angle at its starting value, metres of
     * marker residual per radian (default 1e-3: a 0.1 rad change costs 0.1 mm,
     * against ~30 mm from a marker 0.3 m down the limb). It only settles DOFs the
     * markers leave free (a twist about a bone whose child sits on its axis), so
     * they stay where the previous frame left them instead of wandering. */
    double damping;
    /* NULL (default): damping on every angle. Else POISE_ANGLE_COUNT weights, one
     * per joint angle (same unit, index = DOF - 6), used instead of damping: a
     * stronger hold for DOFs the markers barely observe (the caller knows its
     * marker set), so they follow the previous frame instead of wandering. The
     * array must outlive the call. */
    const double *angle_damping;
    /* 1: the start may be far from the answer (a first frame, a re-start after a
     * gap): Ceres' default initial trust region (1e4). 0 (default): a warm start
     * one frame away; the region starts wide open (1e8), i.e. Gauss-Newton steps
     * from the first iteration, which saves 2-4 iterations per frame. */
    int cold_start;
    /* Corner fits and the subject calibration: 1 holds the neck's twist at rest
     * (20 px per radian; the head takes the turn). Set it when no tag of the
     * layout rides on the neck segment: then the split of the head's axial turn
     * between neck and head is seen by nothing. Default 0. */
    int hold_neck_twist;
    /* Subject calibration only: 1 (default) also solves from a second start, a
     * continuation (placements first held 10x nearer nominal), and keeps the
     * lower final cost: from the layout the plain solve can stop in a wrong
     * basin. 0: the plain solve alone (a start already calibrated). */
    int second_start;
    /* Threads (0, default: every core): with 2 or more,
     * poise_ceres_calibrate_subject solves its two starts side by side. Every
     * solve itself runs on one thread, so the results do not depend on it
     * (Ceres' threaded sums change order from run to run). */
    int threads;
} poise_ceres_options;

void poise_ceres_options_default(poise_ceres_options *opt);

/* One frame: the pose minimising sum_i w_i |X(pose) (local_i + off_i) - target_i|^2
 * (plus opt->damping on the angles), joint angles within poise_dof_limits.
 * offsets may be NULL (all zero); w may be NULL (all one); markers with w_i = 0 are
 * left out (at least 1 must remain). *pose is the start and receives the result.
 * held (48 entries, may be NULL) is the active set of the limits, in and out:
 * held[d] = -1 / +1 when angle d sits at its lower / upper limit because the data
 * push it there; pass the previous frame's to warm-start it, zeros otherwise.
 * Limits are enforced by that active set (see fit/markers_ceres.cc for why not by
 * Ceres' bounds); the result satisfies them exactly. opt may be NULL (defaults).
 * 0 on success. Thread-safe for distinct poses. */
int poise_ceres_fit_markers(const poise_body *body, const poise_ceres_marker *markers,
                            const poise_vec3 *offsets, int n, const poise_vec3 *targets,
                            const double *w, const poise_ceres_options *opt, poise_pose *pose,
                            signed char *held, poise_ceres_summary *summary, poise_error *err);

/* A reusable solver of poise_ceres_fit_markers problems for one body and one
 * marker set: the Ceres problem is built once and every solve only updates the
 * offsets, targets, weights and start, so a tracking loop pays no per-frame
 * problem construction. body and markers must outlive the solver (markers are
 * copied; the body is read at every solve). n >= 1. One thread at a time
 * per solver; distinct solvers are independent. 0 on success (*out set). */
typedef struct poise_ceres_marker_solver poise_ceres_marker_solver;

int poise_ceres_marker_solver_new(const poise_body *body, const poise_ceres_marker *markers, int n,
                                  poise_ceres_marker_solver **out, poise_error *err);

/* One frame, exactly as poise_ceres_fit_markers with the solver's body and
 * markers (offsets, targets and w: n entries as the solver's markers). */
int poise_ceres_marker_solver_solve(poise_ceres_marker_solver *solver, const poise_vec3 *offsets,
                                    const poise_vec3 *targets, const double *w,
                                    const poise_ceres_options *opt, poise_pose *pose,
                                    signed char *held, poise_ceres_summary *summary,
                                    poise_error *err);

/* NULL is fine. */
void poise_ceres_marker_solver_free(poise_ceres_marker_solver *solver);

/* Subject calibration of marker offsets, one Gauss-Newton step of the joint
 * problem sum_f |X(pose_f)(local + off) - target_f|^2 + prior^2 |off|^2 over
 * k frames with every pose taken at its optimum for the current offsets (the
 * pose steps eliminated frame by frame: a Schur complement), so the step
 * accounts for the poses following the offsets. poses: k solved poses;
 * targets: k x n (frame-major); held: k x 48 limit active sets of those solves
 * (held angles stay fixed) or NULL; damping: the angle damping the pose solves
 * used (metres per radian). lm >= 0: Levenberg-Marquardt damping of the
 * reduced system (its diagonal times 1 + lm; 0 = the Gauss-Newton step).
 * offsets (n) in/out; *moved_m (may be NULL) gets
 * the largest offset change. Re-solve the poses and repeat until it is small.
 * 0 on success. */
int poise_ceres_marker_offset_step(const poise_body *body, const poise_ceres_marker *markers, int n,
                                   int k, const poise_pose *poses, const poise_vec3 *targets,
                                   const signed char *held, double damping, double prior, double lm,
                                   poise_vec3 *offsets, double *moved_m, poise_error *err);

/* ---- tag corners seen by cameras (fit/corners_ceres.cc: the per-frame and
 * placement fits; fit/calibrate_ceres.cc: the two calibrations;
 * fit/smooth_ceres.cc: the clip smoother) ---- */

struct poise_camera;

/* One observed corner: camera, the joint carrying the tag, the corner in that
 * joint's frame (metres) and the detected pixel (OpenCV pixel centres). */
typedef struct poise_ceres_corner {
    int camera;
    int joint;
    poise_vec3 local;
    double px[2];
} poise_ceres_corner;

/* One frame: the pose minimising sum_i huber(|project(cam_i, X(pose) local_i) -
 * px_i|^2) (Huber scale huber_px, per corner), plus the angle damping of opt,
 * plus smooth^2 |x - (2 x1 - x2)|^2 when prev1 and prev2 (the two previous
 * frames' poses) are given (second difference; root orientation through its
 * rotation vector relative to prev1). Limits and held as in
 * poise_ceres_fit_markers. 0 on success. */
int poise_ceres_fit_corners(const poise_body *body, const struct poise_camera *cameras,
                            const poise_ceres_corner *corners, int n, double huber_px,
                            const poise_pose *prev1, const poise_pose *prev2, double smooth,
                            const poise_ceres_options *opt, poise_pose *pose, signed char *held,
                            poise_ceres_summary *summary, poise_error *err);

/* The clip smoother: the poses of k consecutive frames solved jointly, minimising
 * sum_i huber(|project(cam_i, X(pose_{frame_of[i]}) local_i) - px_i|^2) over
 * their corners plus smooth^2 |x[f-1] - 2 x[f] + x[f+1]|^2 over every inner
 * frame (the second difference of poise_ceres_fit_corners, root orientation
 * through the change of its angular step), plus opt->damping towards the
 * start and, with opt->hold_neck_twist, that solve's neck-twist rest prior.
 * A gap (frames without a corner, with a frame that has corners or is held on
 * each side within the run) is bridged by minimum jerk when gap_jerk > 0:
 * gap_jerk^2 |x[f+2] - 3 x[f+1] + 3 x[f] - x[f-1]|^2 over every window whose
 * middle frames f, f+1 hold a gap frame or are both gap or edge frames (with
 * gap_reach >= 2: every window that reaches into the gap), the gap's frames
 * without the damping and the neck-twist rest prior (their neighbours hold
 * them), and the gap_reach observed frames each side (its edges) without the
 * second difference (so the motion's accelerations there come from the
 * data). gap_jerk 0: a gap is bridged by the second difference and the
 * damping like any frame.
 * The first nconst frames are held as given (the end of the previous run, so
 * that runs join smoothly). hold (k x 48 flags, may be NULL): DOFs held at
 * their start (angles of a joint no tag of whose subtree is seen from there on
 * to the run's end, which smoothness alone would extrapolate). Limits as an
 * active set, as in poise_ceres_fit_markers. poses[k] in/out. One thread
 * (repeatable). 0 on success. */
int poise_ceres_smooth_corners(const poise_body *body, const struct poise_camera *cameras,
                               const poise_ceres_corner *corners, const int *frame_of, int n, int k,
                               int nconst, const unsigned char *hold, double huber_px,
                               double smooth, double gap_jerk, int gap_reach,
                               const poise_ceres_options *opt, poise_pose *poses,
                               poise_ceres_summary *summary, poise_error *err);

/* The bones both calibrations fit: those whose length moves a joint (lumbar,
 * spine, thorax, neck, clavicles, upper arms, forearms, pelvis halves, thighs,
 * shanks), poise_bone values. The end-site bones (head, hands, feet) carry no
 * tag frame and are left to the height. */
#define POISE_CERES_CALIBRATED_BONES 16
extern const int poise_ceres_calibrated_bones[POISE_CERES_CALIBRATED_BONES];

/* Subject calibration of proportions: k frames' poses and the lengths of the
 * poise_ceres_calibrated_bones (each bone's direction kept) solved
 * jointly from tag corners, placements fixed. corners: all frames' corners;
 * frame_of[i] in [0, k) says whose. poses[k] in/out (limits as Ceres bounds);
 * *body in/out. 0 on success. */
int poise_ceres_calibrate_bones(poise_body *body, const struct poise_camera *cameras,
                                const poise_ceres_corner *corners, const int *frame_of, int n,
                                int k, double huber_px, const poise_ceres_options *opt,
                                poise_pose *poses, poise_ceres_summary *summary, poise_error *err);

/* Subject calibration in one problem: k frames' poses, the bone lengths of
 * poise_ceres_calibrate_bones and every tag's 6-DOF placement (tag frame ->
 * joint frame), jointly from tag corners with a Huber loss (huber_px; per
 * detection where 4 consecutive corners share frame, tag, camera and joint:
 * on the norm of their 8 residuals), plus a
 * prior pulling each placement towards nominal[t]: residual
 * prior_px * (translation offset / sigma_pos_m, rotation offset / sigma_rot_rad),
 * i.e. one sigma of misplacement costs as much as a prior_px corner miss.
 * corners[i].local is the corner in its TAG's frame (not the joint's);
 * corners[i].joint the tag's joint; tag_of[i] in [0, ntags); frame_of[i] in [0,
 * k). placements[ntags] in/out, poses[k] in/out (not bounded by the joint
 * limits), *body in/out. neutral (k flags, may be NULL): frames where the
 * performer stands still in the canonical neutral pose (back and neck
 * straight, shoulders relaxed, head level and forward, hands in line with the
 * forearms, feet flat): their wrist, head, spine, neck and collar angles and
 * their feet's tilt get a prior to zero (100 px per radian), which fixes the
 * orientation of the end segments against their tags (a gauge no motion
 * resolves). opt->hold_neck_twist as in poise_ceres_fit_corners;
 * opt->second_start. Solved by DENSE_SCHUR (the frames' poses eliminated).
 * 0 on success. */
int poise_ceres_calibrate_subject(poise_body *body, const struct poise_camera *cameras,
                                  const poise_ceres_corner *corners, const int *frame_of,
                                  const int *tag_of, int n, int k, poise_xform *placements,
                                  const poise_xform *nominal, int ntags, double sigma_pos_m,
                                  double sigma_rot_rad, double prior_px, double huber_px,
                                  const unsigned char *neutral, const poise_ceres_options *opt,
                                  poise_pose *poses, poise_ceres_summary *summary,
                                  poise_error *err);

/* Tag placement: the rigid transform P (tag frame -> joint frame) minimising
 * sum huber(|project(cam, X_joint * P * c) - px|^2) over observations: for each i,
 * cam index camera[i], the joint's world transform joint_world[i], corner c =
 * tag_corner[i] (tag frame) and pixel px[i]. *P is the start (the nominal
 * placement) and the result. 0 on success. */
int poise_ceres_fit_placement(const struct poise_camera *cameras, const int *camera,
                              const poise_xform *joint_world, const poise_vec3 *tag_corner,
                              const double (*px)[2], int n, double huber_px, poise_xform *P,
                              poise_error *err);

/* The Ceres version string, e.g. "2.1.0". */
const char *poise_ceres_version(void);

#ifdef __cplusplus
}
#endif
#endif
