/* What poise_fit_tracks (fit_tracks.c: options, validation, the stages in
 * order, the metrics) shares with the modules of its stages: the tracking
 * passes and the bridging of unsolved frames (tracks_track.c), the clip
 * smoother (tracks_smooth.c) and the subject calibration
 * (tracks_calibrate.c). Internal to fit/; docs/fitting.md describes the
 * stages. Those that take an err return 0, or -1 with err filled. */
#ifndef POISE_FIT_TRACKS_FIT_H
#define POISE_FIT_TRACKS_FIT_H

#include "poise/body.h"
#include "poise/camera.h"
#include "poise/fit.h"
#include "poise/fit_ceres.h"

/* One fit's inputs, working subject and scratch. */
typedef struct tracks_fit {
    const poise_fit_detection *det;
    const poise_camera *cams;
    int ncam, ntags, nframes;
    poise_fit_tag *tags;          /* working placements */
    const poise_fit_tag *nominal; /* the layout as given */
    int *det_tag;                 /* detection -> tag index */
    long *first, *count;          /* per frame: detections det_order[first .. first + count) */
    long *order;
    const poise_fit_tracks_options *opt;
    poise_body body;
    poise_ceres_corner *corners;  /* scratch, 4 * max detections per frame */
    poise_ceres_corner *corners2; /* the same for the second half's tracking */
    int neutral_used;             /* neutral-stance frames in the last calibration */
    int pass;                     /* calibration pass, 0-based */
    double track_tolerance;       /* function_tolerance of the warm per-frame solves */
    int hold_neck_twist;          /* no layout tag on the neck: poise_ceres_options */
} tracks_fit;

/* ---- fit_tracks.c ---- */

/* Corner c (0..3, AprilTag order) of a tag of side s in the tag frame. */
poise_vec3 tracks_tag_corner(double s, int c);
/* Frame f's corners (every detection's 4, through the working placements)
 * into out, which holds 4 * T->count[f]; returns how many. */
int tracks_frame_corners(const tracks_fit *T, int f, poise_ceres_corner *out);
/* Appends frame f's corners at out + n, each labelled `index` in frame_of
 * (the frame's place in a multi-frame problem). Returns the new count. */
int tracks_append_frame_corners(const tracks_fit *T, int f, int index, poise_ceres_corner *out,
                                int *frame_of, int n);
/* opt->threads, 0 meaning every core. */
int tracks_worker_threads(const tracks_fit *T);
/* The second-difference weight at the clip's frame rate: smoothness is per
 * (1/30 s)^2 of acceleration, so it scales with (fps / 30)^2. */
double tracks_smoothness_weight(const tracks_fit *T);

/* ---- tracks_track.c ---- */

/* Solves frame f from *pose (in/out) with buf as scratch; prev1/prev2 (may be
 * NULL) for the smoothness prior, cold for a start far from the answer, held
 * the limits' active set (in/out); adds the solve's iterations. */
int tracks_solve_frame(tracks_fit *T, poise_ceres_corner *buf, int f, const poise_pose *prev1,
                       const poise_pose *prev2, int cold, poise_pose *pose, signed char *held,
                       int *iterations, poise_error *err);
/* Joints whose subtree holds a tag detected in frame f: bit j set. */
unsigned tracks_seen_joints(const tracks_fit *T, int f);
/* One tracking pass over every unflagged frame (in halves side by side for a
 * long clip); have_prior: poses holds the previous pass's, a candidate after
 * a gap. Adds the iterations to *iters. */
int tracks_track_pass(tracks_fit *T, poise_pose *poses, const unsigned char *flagged,
                      int have_prior, long *iters, poise_error *err);
/* Holds, then interpolates, each joint's angles over the frames where no tag
 * below it is seen. Returns the (joint, frame) pairs bridged, -1 when out of
 * memory. */
long tracks_bridge_unseen_joints(tracks_fit *T, poise_pose *poses, const unsigned char *flagged);
/* Fills the flagged frames between the nearest solved ones. */
void tracks_bridge(tracks_fit *T, poise_pose *poses, const unsigned char *flagged);

/* ---- tracks_smooth.c ---- */

/* The clip smoother over the first to the last solved frame (in place). */
int tracks_smooth_clip(tracks_fit *T, poise_pose *poses, const unsigned char *flagged,
                       poise_error *err);

/* ---- tracks_calibrate.c ---- */

/* One calibration pass (T->pass) from the tracked poses: the subject's bone
 * lengths (T->body) and tag placements (T->tags). */
int tracks_calibrate(tracks_fit *T, poise_pose *poses, const unsigned char *flagged,
                     poise_error *err);
/* Re-estimates the height from the calibrated bones and rebuilds the body at
 * it, the calibrated lengths kept. */
int tracks_restate_height(poise_body *body, poise_error *err);

#endif
