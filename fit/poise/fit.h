/* Fitting: the canonical body (poise/body.h) fitted to recorded clips of any rig
 * and (see the tracks section) to AprilTag tracks seen by 1..N cameras.
 *
 * One formulation for both inputs (DESIGN.md "Capture and fit"): markers rigidly
 * attached to canonical segments, a per-frame pose of 48 DOFs (root position,
 * root orientation, 42 joint angles with the anatomical limits of
 * poise_dof_limits as bounds), subject calibration on a spread of frames first,
 * then tracking over the whole clip with each frame warm-started from the last.
 * The solves are Ceres problems behind fit/poise/fit_ceres.h; nothing here
 * prints (Ceres and glog are silenced) and nothing exits.
 *
 * Units: metres, radians, seconds; errors in reports are millimetres. */
#ifndef POISE_FIT_H
#define POISE_FIT_H

#include "poise/body.h"
#include "poise/clip.h"
#include "poise/error.h"
#include "poise/rigmap.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- recorded clips ---- */

/* Options of poise_fit_clip. Fill with poise_fit_clip_options_default, then change
 * fields; every default is what the acceptance tests use. */
typedef struct poise_fit_clip_options {
    /* Worker threads for the tracking pass (the clip is cut into this many
     * chunks, each warm-started from the calibration pass). Default 2. 1 gives
     * bit-identical results run to run; more only changes chunk boundaries. */
    int threads;
    /* Frames used for subject calibration (marker offsets), spread evenly over
     * the clip. Default 24. More frames cost ~10 ms each and help only when the
     * clip's poses vary little; fewer than 8 makes offsets unreliable. */
    int calibration_frames;
    /* 1 (default): fit each marker's offset from its canonical joint (the source
     * joint centre need not sit where ours does: CMU LowerBack vs our abdomen,
     * Bandai Shoulder_L vs our collar). 0: markers sit exactly on our joints. */
    int fit_offsets;
    /* Weight of the prior pulling marker offsets towards zero, relative to one
     * marker's position residual (metres / metres). Default 0.05: an offset of
     * 2 cm costs as much as a 1 mm miss; it only settles directions the data
     * leave free. */
    double offset_prior;
    /* Iteration cap of each per-frame solve (Levenberg-Marquardt, bounded) in
     * tracking. Default 10: the solves that reach it creep along directions
     * the markers barely see (a twist) at < 0.01 mm per iteration; 20 cost 20%
     * more time on CMU 131_01 for the same median error. Each frame starts
     * from a constant-velocity prediction of the previous two. */
    int max_iterations;
    /* Relative cost decrease at which a frame stops (Ceres function tolerance).
     * Default 1e-6: fitted positions move < 0.01 mm past it. */
    double function_tolerance;
    /* 1 (default): each frame starts from a constant-velocity prediction of the
     * previous two; 0: from the previous frame. */
    int predict;
    /* Offset step of the subject calibration. 0 (default): closed form with the
     * poses held. 1: the Gauss-Newton step of the joint pose + offset problem
     * with the poses eliminated (poise_ceres_marker_offset_step; closed form
     * when it overshoots or with fewer than 8 calibration frames): fits the
     * markers better (median mapped-joint error on Bandai 0.3-0.6 -> 0.2-0.5
     * mm, CMU 131_01 1.9 -> 1.8 mm, Mixamo 1.4 -> 1.2 mm), but its fits change
     * restyle outcomes (the torso-help reach of tests/cli/restyle.sh popped on
     * guide_normal), so it is not the default yet. */
    int calibration_gauss_newton;
} poise_fit_clip_options;

void poise_fit_clip_options_default(poise_fit_clip_options *opt);

/* What a clip fit produced. Owns poses; free with poise_fit_clip_result_free. */
typedef struct poise_fit_clip_result {
    poise_body body;   /* proportions taken from the source (see poise_fit_clip) */
    int nframes;       /* = source frames */
    double frame_time; /* = source frame time, seconds */
    poise_pose *poses; /* nframes fitted poses (owned) */
    /* Markers: one per mapped target (poise_rigmap targets: canonical joints, then
     * end sites). mapped[t] = 1 when target t had a source joint. */
    int mapped[POISE_RIGMAP_TARGET_COUNT];
    int nmarkers;
    /* Fitted offset of each marker from its canonical point, in the frame of the
     * joint that carries it (a joint's marker rides on the parent segment; an end
     * site's on its parent joint), metres. 0 for unmapped targets. */
    poise_vec3 marker_offset[POISE_RIGMAP_TARGET_COUNT];
    /* Position error |fitted marker - source joint| per target over frames, mm:
     * median and maximum (NaN for unmapped targets). */
    double target_median_mm[POISE_RIGMAP_TARGET_COUNT];
    double target_max_mm[POISE_RIGMAP_TARGET_COUNT];
    /* Over all mapped targets and frames, mm. */
    double error_median_mm, error_max_mm, error_mean_mm;
    /* Same, measured at our joint centres (marker offsets not applied): how far
     * the source's joint centres sit from ours. */
    double centre_error_median_mm;
    int calibration_frames;     /* frames actually used */
    int calibration_rounds;     /* alternation rounds (poses, then offsets) */
    int calibration_iterations; /* pose-solve iterations summed over them */
    double mean_iterations;     /* per-frame solver iterations in tracking, mean */
    double time_s;              /* wall time of the whole fit */
    double calibration_time_s;  /* of which subject calibration */
    double coarse_time_s;       /* of which the coarse pass (frame 0 included) */
    double tracking_time_s;     /* of which the tracking pass */
    long solver_iterations;     /* Ceres iterations of all stages, summed */
} poise_fit_clip_result;

/* Fits the canonical body to a clip of any rig through a rig map: every mapped
 * source joint (and end site) is a 3-D marker.
 * - Proportions from the source: height from poise_rigmap_height_m, then each
 *   canonical bone whose two ends are mapped (and chest -> collar) gets the median over
 *   frames of the distance between the two source joints, directions kept
 *   from the default body; a length the source has as 0 becomes 1 mm (CMU
 *   rigs put Spine1, Neck and the shoulders at one point). Unmapped bones keep
 *   the height-scaled default. When the
 *   map is the identity on a canonical-rig clip (poise_fit_rigmap_canonical) the
 *   body takes the clip's offsets verbatim.
 * - Frame 0 is initialised globally: root orientation from the hips and spine
 *   markers (a frame built from them, refined by rigid alignment), angles 0,
 *   then a full solve. Every later frame starts from the previous solution; the
 *   root orientation is solved as a rotation-vector offset on the left of the
 *   previous frame's orientation.
 * - Subject calibration (fit_offsets): on calibration_frames frames, alternate
 *   pose solves and closed-form marker offsets until the offsets stop moving
 *   (0.1 mm); then the tracking pass over all frames with the offsets fixed.
 * Fails (non-zero, err set, *res empty) on a clip without frames, a map with
 * fewer than 6 mapped targets or without the pelvis and both hips (nothing to
 * hold the root), non-finite source positions, or a Ceres failure. */
int poise_fit_clip(const poise_clip *clip, const poise_rigmap *map,
                   const poise_fit_clip_options *opt, poise_fit_clip_result *res, poise_error *err);

void poise_fit_clip_result_free(poise_fit_clip_result *res);

/* The identity map of a canonical-rig clip (joints named as poise_joint_name,
 * End Sites below head, wrists and ankles): 1 when every canonical joint is found
 * (map filled, method "canonical"), 0 otherwise (map cleared). Presets and the
 * heuristic do not know the canonical names; poise fit tries this first. */
int poise_fit_rigmap_canonical(const poise_clip *clip, poise_rigmap *map);

/* ---- evaluation (canonical clips against the truth) ---- */

/* Metrics of a test motion against the truth, both on the canonical body (each
 * with its own proportions). Points: the 19 joints and 5 end sites. */
typedef struct poise_eval_result {
    int nframes;
    double mpjpe_mm;      /* mean over frames and points of |p_test - p_truth| */
    double max_error_mm;  /* largest single point error */
    double angle_rms_deg; /* RMS over frames and the 18 non-root joints of the
                             angle of R_truth^-1 R_test (local rotations) */
    /* RMS over frames and segments of the angle between the truth's and the
     * test's world direction of each segment (parent joint -> joint or end
     * site; segments shorter than 1 mm skipped). Blind to twist about a
     * segment, which joint and end-site positions cannot see (wrist roll, head
     * yaw under the head top); angle_rms_deg includes those twists. */
    double segment_dir_rms_deg;
    double root_pos_mm;                         /* mean root (pelvis) position error */
    double root_angle_deg;                      /* RMS root orientation error */
    double point_mm[POISE_RIGMAP_TARGET_COUNT]; /* mean error per point (targets
                                                  order: joints, then end sites) */
    double joint_angle_deg[POISE_JOINT_COUNT];  /* RMS angle error per joint */
} poise_eval_result;

/* Compares n poses of `test` (on test_body) with n poses of `truth` (on
 * truth_body), frame by frame. frame_mm (n entries, may be NULL) receives
 * each frame's mean point error (mm), which shows where a fit goes wrong.
 * Fails when n < 1. */
int poise_eval_poses(const poise_body *truth_body, const poise_pose *truth,
                     const poise_body *test_body, const poise_pose *test, int n,
                     poise_eval_result *out, double *frame_mm, poise_error *err);

/* ---- AprilTag tracks ---- */

/* A tag on a segment (the layout file's entry, data-synthetic/layout.h format):
 * its id, the joint whose frame carries it, the side of its black square and its
 * pose (tag frame -> joint frame; tag frame: origin at the centre, x = bitmap
 * right, y = bitmap down, z into the tag). Corners, AprilTag order, in the tag
 * frame: (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2), z = 0. */
typedef struct poise_fit_tag {
    int id;
    int joint;
    double size;
    poise_xform pose;
} poise_fit_tag;

/* Options of poise_fit_tracks; fill with poise_fit_tracks_options_default. */
typedef struct poise_fit_tracks_options {
    /* Starting standing height, metres (default 1.70); the calibration scales
     * the body from there. */
    double height;
    /* A subject calibrated before (poise fit --save-subject: proportions; the
     * tags passed in then carry its calibrated placements), or NULL (default):
     * the body of `height`. With fit_placements and fit_proportions both 0 the
     * clip is tracked with it as it is, without calibration. */
    const poise_body *body;
    /* Frames for subject calibration (default 120), chosen among the frames
     * with enough observations for the variety of their tracked poses
     * (farthest-point sampling in joint-angle space; all of them when fewer),
     * in every pass. Cost grows about linearly
     * (studio4: ~12 s CPU per pass at 120). Too few leave weakly seen lengths
     * to the priors: 60 frames left the right forearm 1.9 % long there. */
    int calibration_frames;
    /* Frames for the last calibration pass (default 360), which starts from
     * the previous pass's subject, in its basin: more frames shrink what the
     * choice of frames does to the subject. studio4 at 30 frames/s (706
     * frames) with 120 / 240 / 360 / all frames in the last pass: MPJPE 0.87
     * / 0.74 / 0.82 / 0.81 mm; with 30 % of the detections dropped plus
     * 10-frame gaps (three draws) 1.75-1.98 mm at 120, 1.35-1.61 at 360 (threaded runs; one
     * thread: 1.49 on the test's draw). Costs about 4 s more at 360 there. */
    int final_calibration_frames;
    /* Passes of (track every frame, calibrate): the second starts from poses
     * tracked with the first pass's subject, which leaves a wrong basin the
     * nominal layout's poses can start in (default 2; below 1 counts as 1). */
    int calibration_passes;
    /* Alternation rounds of the calibration when only one of fit_placements
     * and fit_proportions is set (tag placements, then bone lengths with the
     * poses, then the poses again). Default 3. */
    int calibration_rounds;
    /* 1 (default): fit each tag's placement on its segment (6 DOF, from the
     * nominal layout). */
    int fit_placements;
    /* 1 (default): fit the lengths of the bones that carry joints (spine,
     * neck, clavicles, arms, pelvis halves, legs) jointly with the calibration
     * frames' poses (poise_ceres_calibrate_bones), after each round's
     * placements. Head, hand and foot lengths carry no tag frame and keep the
     * proportions of `height`; a bone no tag below it sees keeps its start. */
    int fit_proportions;
    /* Huber loss scale, pixels (default 2): corners further off than this
     * count linearly (a bad detection cannot drag the body). In the subject
     * calibration it applies to a detection's 4 corners together (the norm
     * of their 8 residuals; poise_ceres_calibrate_subject). */
    double huber_px;
    /* Weight of the second-difference smoothness prior, pixels of residual per
     * (metre or radian) of x_f - 2 x_{f-1} + x_{f-2} at 30 frames/s (default
     * 5). 0 disables. It acts on acceleration: at another frame rate the weight
     * applied is smoothness * (fps / 30)^2, so the same motion costs the same.
     * 50 held fast wrists back: studio4's range of motion at 30 frames/s gave
     * MPJPE 5.4 mm, hands 35 degrees off, against 1.2 mm with 5. */
    double smoothness;
    /* Frame rate of the tracked videos, frames per second, in [POISE_FPS_MIN,
     * POISE_FPS_MAX] of poise/tracks.h, 0.1 to 1000 (default 30). */
    double fps;
    /* Frames [neutral_first, neutral_end) show the performer standing still in
     * the canonical neutral pose (head level and facing forward, hands in line
     * with the forearms, feet flat on the floor): the static trial of a capture
     * session. Up to 3 of them join the subject calibration with that pose as a
     * prior, which fixes how the hands, head and feet sit against their tags
     * (no motion shows it: a constant turn at the wrist is absorbed by the hand
     * tag's placement). Default 0, 0: none (the nominal layout decides). A
     * range outside the clip, one where no frame has min_corners, or one given
     * without both fit_placements and fit_proportions is an error. */
    int neutral_first, neutral_end;
    /* A frame with fewer observed corners than this is not solved: it is
     * interpolated from its neighbours and flagged (default 12, three tags). */
    int min_corners;
    /* Iteration cap per frame (default 20). */
    int max_iterations;
    /* 1 (default): after the frame-by-frame tracking, solve the clip's poses
     * jointly (poise_ceres_smooth_corners, in overlapping runs of frames), so
     * each frame's smoothness sees the frames after it as well as before, and
     * a gap is bridged by the motion on both sides. 0: the frame-by-frame
     * result, gaps interpolated linearly. */
    int smooth_clip;
    /* Threads (0, default: every core): with 2 or more the subject
     * calibration's two starts, and the two halves of the tracking pass (a
     * clip of 120 frames or more) and of the clip smoother (over 220), run
     * side by side. The result does not depend on it, bit for bit. */
    int threads;
    /* Progress (NULL, default: none): called from the calling thread as each
     * stage of the fit starts, with its name ("tracking", "calibrating",
     * "smoothing") and how many of the fit's `total` stages are done, and
     * once at the end with stage "done" and done == total. */
    void (*progress)(void *ctx, const char *stage, int done, int total);
    void *progress_ctx;
} poise_fit_tracks_options;

void poise_fit_tracks_options_default(poise_fit_tracks_options *opt);

/* One detection: camera index (rig order), tag id, 4 corners (pixels, OpenCV
 * pixel centres, AprilTag order). Same fields as poise_track_row. */
typedef struct poise_fit_detection {
    int frame, camera, tag_id;
    double corners[4][2];
} poise_fit_detection;

typedef struct poise_fit_tracks_result {
    poise_body body; /* fitted proportions */
    int nframes;
    poise_pose *poses;      /* nframes (owned) */
    unsigned char *flagged; /* nframes: 1 = too few observations, interpolated (owned) */
    int nflagged;
    /* (joint, frame) pairs whose angles were interpolated because no tag below
     * the joint was detected in that frame (a hand out of view). */
    long bridged_joint_frames;
    int neutral_frames_used; /* neutral-stance frames in the subject calibration */
    int ntags;
    poise_fit_tag *tags; /* fitted placements, layout order (owned) */
    double *tag_rms_px;  /* ntags: reprojection RMS per tag (NaN if never seen) (owned) */
    int ncameras;
    double *camera_rms_px; /* ncameras (owned) */
    double rms_px;         /* over every corner used */
    long corners_used;
    double mean_iterations; /* per solved frame */
    double time_s, calibration_time_s;
} poise_fit_tracks_result;

/* Fits the canonical body to tag detections in 1..N calibrated cameras (the same
 * code for one camera and for N). cameras: the rig (capture/poise/camera.h
 * model, distortion included). Every detection must name a camera in
 * [0, ncameras) and a tag in `tags` (else an error naming both); no detection at
 * all is an error. nframes: frames of the clip (detections past it are an
 * error). Stages (docs/fitting.md): per-frame initialisation from the tags seen
 * (per-tag homography pose in each camera -> 3-D corners -> marker fit),
 * subject calibration on a spread of frames, tracking over every frame with
 * the reprojection residual of every corner in every camera, a Huber loss,
 * second-difference smoothness and the joint limits. */
struct poise_camera;
int poise_fit_tracks(const poise_fit_detection *det, long ndet, int nframes,
                     const struct poise_camera *cameras, int ncameras, const poise_fit_tag *tags,
                     int ntags, const poise_fit_tracks_options *opt, poise_fit_tracks_result *res,
                     poise_error *err);

void poise_fit_tracks_result_free(poise_fit_tracks_result *res);

#ifdef __cplusplus
}
#endif
#endif
