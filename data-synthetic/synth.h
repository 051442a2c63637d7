/* The synthetic sequence generator behind `poise synth`.
 *
 * From a scene (scene.h) it writes into a directory (created if missing):
 *   <camera>.avi          one MJPG video per camera (grey), in rig order
 *   rig.json              the true cameras (capture/poise/rig.h format)
 *   layout.json           the nominal tag layout (layout.h format)
 *   placements_true.json  the true tag placements (same format)
 *   truth.bvh             the true motion on the canonical rig (poise/canonical_bvh.h)
 *   truth_corners.csv     every tag in every camera and frame: the track format
 *                         frame,camera,tag_id,x0,y0,x1,y1,x2,y2,x3,y3,margin plus
 *                         `visible`; pixels in OpenCV pixel-centre convention,
 *                         AprilTag corner order; margin = the projected side
 *                         length in pixels (mean of the four sides); visible =
 *                         fraction of the black square unoccluded and inside the
 *                         image (0..1), at the frame's instant
 *   calib/...             calibration sequences (calib.h), unless disabled
 * Every file is written under a temporary name and renamed when complete.
 *
 * Truth is exact by construction: the poses rendered at each frame's instant are
 * the ones read back from truth.bvh, the tags are the ones read back from
 * placements_true.json, the cameras are rig.json's, and the corners are
 * poise_tag_corners_px of those (render.h), so re-projecting the files
 * reproduces truth_corners.csv to its printed precision (1e-6 px).
 *
 * Determinism: same scene, frames and seed -> byte-identical files, whatever the
 * thread count (each camera-frame's noise is seeded from (seed, frame, camera)). */
#ifndef POISE_SYNTH_H
#define POISE_SYNTH_H

#include <stdint.h>

#include "poise/error.h"
#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Progress callback: stage name ("render", "calibration"), units done, total. */
typedef void (*poise_synth_progress_fn)(void *ctx, const char *stage, int done, int total);

typedef struct poise_synth_options {
    int frames;   /* frame count; 0 = poise_scene_frame_count */
    int use_seed; /* 1: use `seed` instead of the scene's */
    uint64_t seed;
    int threads;     /* render threads, 1..16 (default 2) */
    int calibration; /* -1 = as the scene says, 0 = skip, 1 = write */
    int videos;      /* 1 (default): write the videos; 0: truth files only (tests) */
    poise_synth_progress_fn progress; /* may be NULL */
    void *progress_ctx;
} poise_synth_options;

void poise_synth_options_default(poise_synth_options *opt);

typedef struct poise_synth_report {
    int frames, cameras, tags;
    long camera_frames;    /* rendered camera-frames (sequence only) */
    double render_seconds; /* wall time spent rendering + encoding the sequence */
} poise_synth_report;

/* Generates the sequence into out_dir. 0 on success; on failure err says what
 * failed (file names included) and no output file is left half-written. */
int poise_synth_run(const poise_scene *scene, const char *out_dir, const poise_synth_options *opt,
                    poise_synth_report *report, poise_error *err);

/* Creates a directory and its parents (like mkdir -p). */
int poise_synth_mkdirs(const char *dir, poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
