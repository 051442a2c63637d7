/* The tag tracker: AprilTag detection over whole videos (1..N cameras) or stills,
 * frames in parallel, producing track rows (poise/tracks.h).
 *
 * Parallelism: each camera's frames are cut into chunks of `chunk` consecutive
 * frames; worker threads take chunks in order, read them from the camera's source
 * (decoding is sequential per camera, parallel across cameras) and detect on them
 * independently. Results do not depend on the thread count.
 *
 * Region-of-interest (ROI) mode: within a chunk, each tag found in the previous
 * frames gets a predicted region (constant velocity from its last two sightings,
 * grown by a margin that widens while the tag is lost), overlapping regions are
 * merged, and the detector runs only inside them. A full-frame pass runs on the
 * first frame of every chunk and every `full_every` frames so that new tags are
 * found; a tag appearing elsewhere is found at the next full pass, which is the
 * only recall ROI mode can lose. */
#ifndef POISE_TRACK_H
#define POISE_TRACK_H

#include "poise/error.h"
#include "poise/image.h"
#include "poise/tags.h"
#include "poise/tracks.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A sequential frame source (one camera). read() fills *frame (reallocating it;
 * the tracker frees it) and returns 1 for a frame, 0 at the end, -1 on error (err
 * set). Called by one thread at a time. */
typedef struct poise_frame_source {
    void *ctx;
    int (*read)(void *ctx, poise_image *frame, poise_error *err);
    const char *name; /* for messages, e.g. the file name */
} poise_frame_source;

typedef struct poise_track_options {
    poise_tag_options tag; /* detector settings (see poise/tags.h) */
    /* Worker threads, each with its own detector (default 2). */
    int threads;
    /* 1 (default): region-of-interest mode; 0: every frame full-frame. */
    int roi;
    /* ROI mode: a full-frame pass every this many frames (default 8). Lower finds
     * newly visible tags sooner, at more cost. */
    int full_every;
    /* ROI mode: margin around a tag's predicted box, as a fraction of the tag's
     * size (default 0.75), and at least roi_min_margin pixels (default 24). */
    double roi_margin;
    int roi_min_margin;
    /* ROI mode: every this many frames (default 1; 0 = never) the detector searches
     * one region enclosing all the predicted ones instead of each: on body-worn
     * tags this finds most tags coming into view between full passes (studio4:
     * 99.0 % of the full-frame detections instead of 98.4 %, at the same cost). */
    int roi_union_every;
    /* ROI mode: frames a lost tag keeps its (growing) region (default 8). */
    int lost_frames;
    /* Following (poise_tag_follow): a tag seen in the last `follow` frames (default
     * 0 = off) that the detector misses is looked for at its predicted corners
     * (constant velocity per corner) by aligning its own pattern there; the
     * detection is kept when every check of follow_opts passes. Works with and
     * without ROI mode (docs/tracking.md has the measurements). */
    int follow;
    poise_tag_follow_options follow_opts;
    /* 1: every detection's corners are re-fitted by aligning the tag's pattern
     * from them (poise_tag_follow, 1 px search) and replaced when verified and
     * within 1 px (default 0). */
    int refine_corners;
    /* Frames per work unit (default 48). ROI state starts afresh at each chunk. */
    int chunk;
    /* Only frames whose index is a multiple of this are detected (default 1);
     * the others are decoded and skipped (for calibration sweeps). */
    int frame_step;
    /* poise_track_videos: 1 (default) decodes MJPG videos to grey directly (the
     * luma alone: ~20 % less decoding time than FFmpeg's BGR and a conversion;
     * pixels differ by rounding only); 0 always uses poise_video_reader. */
    int grey_decode;
    /* Called after each chunk from a worker thread (serialised): frames done so far
     * over all cameras, and the total if known (else 0). May be NULL. */
    void (*progress)(void *ctx, long done, long total);
    void *progress_ctx;
} poise_track_options;

/* What a run did (for reports and the benchmark). */
typedef struct poise_track_stats {
    long frames;          /* camera-frames read */
    long detected_frames; /* camera-frames detected on (frame_step) */
    long full_passes;     /* full-frame detector calls */
    long roi_passes;      /* region detector calls */
    double roi_area;      /* mean fraction of the frame searched on ROI frames */
    long detections;      /* rows produced */
    long followed;        /* of which found by following (opts.follow) */
    int frames_per_camera[POISE_TRACKS_MAX_CAMERAS];
} poise_track_stats;

void poise_track_options_default(poise_track_options *opts);

/* Tracks ncams sources (camera i = sources[i]) into out (appended; out->ncameras and
 * nframes set; rows unsorted). stats may be NULL. Fails on a source read error
 * (err names the source and frame) or out of memory; out is then freed. Sources
 * ending at different frames are not an error here: stats->frames_per_camera says
 * where each ended. */
int poise_track_sources(const poise_frame_source *sources, int ncams,
                        const poise_track_options *opts, poise_tracks *out,
                        poise_track_stats *stats, poise_error *err);

/* Opens one video per camera and tracks them. Before any work it fails when a video
 * is missing or undecodable, when frame sizes differ from expect_w/expect_h (if
 * non-NULL: per camera, e.g. from the rig; 0 = any), or when the containers report
 * different frame counts. After the run it fails if a video ended early or held a
 * corrupt frame (err names the file and frame). */
int poise_track_videos(const char *const *paths, int ncams, const int *expect_w,
                       const int *expect_h, const poise_track_options *opts, poise_tracks *out,
                       poise_track_stats *stats, poise_error *err);

/* Tracks stills as one camera: image i is frame i; ROI mode does not apply. Fails on
 * the first unreadable image, naming it. */
int poise_track_images(const char *const *paths, int n, const poise_track_options *opts,
                       poise_tracks *out, poise_track_stats *stats, poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
