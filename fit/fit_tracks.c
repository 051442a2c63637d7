/* poise_fit_tracks: the canonical body fitted to AprilTag corners seen by 1..N
 * cameras (fit/poise/fit.h; docs/fitting.md). This file holds the options,
 * the validation of the input, the stages in order (tracking passes and
 * subject calibrations, the final tracking pass, the bridging, the clip
 * smoother: tracks_track.c, tracks_calibrate.c, tracks_smooth.c), the
 * reprojection metrics, and the helpers the stages share (tracks_fit.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit_util.h"
#include "poise/camera.h"
#include "poise/fit.h"
#include "poise/fit_ceres.h"
#include "poise/tracks.h"
#include "tracks_fit.h"

void poise_fit_tracks_options_default(poise_fit_tracks_options *o) {
    o->height = 1.70;
    o->body = NULL;
    o->progress = NULL;
    o->progress_ctx = NULL;
    o->calibration_frames = 120;
    o->final_calibration_frames = 360;
    o->calibration_passes = 2;
    o->calibration_rounds = 3;
    o->fit_placements = 1;
    o->fit_proportions = 1;
    o->huber_px = 2.0;
    o->smoothness = 5.0;
    o->fps = 30.0;
    o->neutral_first = 0;
    o->neutral_end = 0;
    o->min_corners = 12;
    o->max_iterations = 20;
    o->smooth_clip = 1;
    o->threads = 0;
}

void poise_fit_tracks_result_free(poise_fit_tracks_result *r) {
    free(r->poses), free(r->flagged), free(r->tags), free(r->tag_rms_px), free(r->camera_rms_px);
    memset(r, 0, sizeof *r);
}

/* Corner c of a tag of side s in the tag frame (AprilTag order). */
poise_vec3 tracks_tag_corner(double s, int c) {
    static const double sx[4] = {-1, 1, 1, -1}, sy[4] = {1, 1, -1, -1};
    return poise_v3(0.5 * s * sx[c], 0.5 * s * sy[c], 0);
}
int tracks_frame_corners(const tracks_fit *T, int f, poise_ceres_corner *out) {
    int n = 0;
    for (long k = T->first[f]; k < T->first[f] + T->count[f]; k++) {
        long d = T->order[k];
        const poise_fit_tag *tag = &T->tags[T->det_tag[d]];
        for (int c = 0; c < 4; c++) {
            out[n].camera = T->det[d].camera;
            out[n].joint = tag->joint;
            out[n].local = poise_xform_apply(tag->pose, tracks_tag_corner(tag->size, c));
            out[n].px[0] = T->det[d].corners[c][0];
            out[n].px[1] = T->det[d].corners[c][1];
            n++;
        }
    }
    return n;
}

/* Appends frame f's corners at out + n, each labelled `index` in frame_of
 * (the frame's place in a multi-frame problem). Returns the new count. */
int tracks_append_frame_corners(const tracks_fit *T, int f, int index, poise_ceres_corner *out,
                                int *frame_of, int n) {
    int m = tracks_frame_corners(T, f, out + n);
    for (int q = 0; q < m; q++)
        frame_of[n + q] = index;
    return n + m;
}

/* opt->threads, 0 meaning every core. */
int tracks_worker_threads(const tracks_fit *T) {
    return T->opt->threads > 0 ? T->opt->threads : fit_cores();
}

/* The second-difference weight at the clip's frame rate: smoothness is per
 * (1/30 s)^2 of acceleration, so it scales with (fps / 30)^2. */
double tracks_smoothness_weight(const tracks_fit *T) {
    double rate = T->opt->fps / 30.0;
    return T->opt->smoothness * rate * rate;
}

/* ---- metrics ---- */

static int measure(tracks_fit *T, const poise_pose *poses, const unsigned char *flagged,
                   poise_fit_tracks_result *res, poise_error *err) {
    double *tss = calloc((size_t)T->ntags, sizeof *tss),
           *css = calloc((size_t)T->ncam, sizeof *css);
    long *tn = calloc((size_t)T->ntags, sizeof *tn), *cn = calloc((size_t)T->ncam, sizeof *cn);
    if (!tss || !css || !tn || !cn) {
        free(tss), free(css), free(tn), free(cn);
        return poise_error_set(err, "fit: out of memory");
    }
    double ss = 0;
    long n = 0;
    for (int f = 0; f < T->nframes; f++) {
        if (flagged[f]) continue;
        poise_fk fk;
        poise_fk_compute(&T->body, &poses[f], &fk);
        for (long q = T->first[f]; q < T->first[f] + T->count[f]; q++) {
            long d = T->order[q];
            int t = T->det_tag[d], cam = T->det[d].camera;
            for (int c = 0; c < 4; c++) {
                poise_vec3 local =
                    poise_xform_apply(T->tags[t].pose, tracks_tag_corner(T->tags[t].size, c));
                poise_vec3 w = poise_xform_apply(fk.joint[T->tags[t].joint], local);
                double px[2];
                poise_camera_project(&T->cams[cam], w, px, NULL);
                double e = (px[0] - T->det[d].corners[c][0]) * (px[0] - T->det[d].corners[c][0]) +
                           (px[1] - T->det[d].corners[c][1]) * (px[1] - T->det[d].corners[c][1]);
                ss += e, n++;
                tss[t] += e, tn[t]++;
                css[cam] += e, cn[cam]++;
            }
        }
    }
    res->rms_px = n ? sqrt(ss / n) : NAN;
    res->corners_used = n;
    res->tag_rms_px = malloc(sizeof *res->tag_rms_px * (size_t)T->ntags);
    res->camera_rms_px = malloc(sizeof *res->camera_rms_px * (size_t)T->ncam);
    if (res->tag_rms_px && res->camera_rms_px) {
        for (int t = 0; t < T->ntags; t++)
            res->tag_rms_px[t] = tn[t] ? sqrt(tss[t] / tn[t]) : NAN;
        for (int c = 0; c < T->ncam; c++)
            res->camera_rms_px[c] = cn[c] ? sqrt(css[c] / cn[c]) : NAN;
    }
    free(tss), free(css), free(tn), free(cn);
    if (!res->tag_rms_px || !res->camera_rms_px) return poise_error_set(err, "fit: out of memory");
    return 0;
}

/* ---- entry ---- */

static int validate(tracks_fit *T, long ndet, poise_error *err) {
    if (ndet < 1) return poise_error_set(err, "fit: the tracks hold no detection");
    if (T->ncam < 1) return poise_error_set(err, "fit: the rig has no camera");
    if (T->ntags < 1) return poise_error_set(err, "fit: the layout has no tag");
    for (int t = 0; t < T->ntags; t++) {
        if (T->tags[t].joint < 0 || T->tags[t].joint >= POISE_JOINT_COUNT || !(T->tags[t].size > 0))
            return poise_error_set(err, "fit: layout tag %d: bad segment or size", T->tags[t].id);
        for (int u = 0; u < t; u++)
            if (T->tags[u].id == T->tags[t].id)
                return poise_error_set(err, "fit: layout: tag id %d appears twice", T->tags[t].id);
    }
    for (int c = 0; c < T->ncam; c++)
        if (poise_camera_validate(&T->cams[c], err))
            return poise_error_prefix(err, "fit: rig camera %d (%s)", c, T->cams[c].name);
    for (long d = 0; d < ndet; d++) {
        const poise_fit_detection *D = &T->det[d];
        if (D->camera < 0 || D->camera >= T->ncam)
            return poise_error_set(err,
                                   "fit: detection %ld (frame %d, tag %d) names camera %d but the "
                                   "rig has %d camera(s)",
                                   d, D->frame, D->tag_id, D->camera, T->ncam);
        if (D->frame < 0 || D->frame >= T->nframes)
            return poise_error_set(err, "fit: detection %ld: frame %d outside 0..%d", d, D->frame,
                                   T->nframes - 1);
        int t = -1;
        for (int u = 0; u < T->ntags && t < 0; u++)
            if (T->tags[u].id == D->tag_id) t = u;
        if (t < 0)
            return poise_error_set(err,
                                   "fit: detection %ld (frame %d, camera %d) is tag %d, which the "
                                   "layout does not place on any segment",
                                   d, D->frame, D->camera, D->tag_id);
        T->det_tag[d] = t;
        for (int c = 0; c < 4; c++)
            if (!isfinite(D->corners[c][0]) || !isfinite(D->corners[c][1]))
                return poise_error_set(err, "fit: detection %ld: corner %d is not finite", d, c);
    }
    return 0;
}

/* The fit's stages for opt->progress: stage() announces the next one, and
 * stages_done() the end. */
typedef struct stage_meter {
    const poise_fit_tracks_options *opt;
    int done, total;
} stage_meter;

static void stage(stage_meter *m, const char *name) {
    if (m->opt->progress) m->opt->progress(m->opt->progress_ctx, name, m->done, m->total);
    m->done++;
}

static void stages_done(const stage_meter *m) {
    if (m->opt->progress) m->opt->progress(m->opt->progress_ctx, "done", m->total, m->total);
}

int poise_fit_tracks(const poise_fit_detection *det, long ndet, int nframes,
                     const poise_camera *cameras, int ncameras, const poise_fit_tag *tags,
                     int ntags, const poise_fit_tracks_options *opt_in,
                     poise_fit_tracks_result *res, poise_error *err) {
    double t0 = fit_now_s();
    memset(res, 0, sizeof *res);
    poise_fit_tracks_options opt;
    if (opt_in)
        opt = *opt_in;
    else
        poise_fit_tracks_options_default(&opt);
    if (nframes < 1) return poise_error_set(err, "fit: no frames");
    if (!(opt.fps >= POISE_FPS_MIN && opt.fps <= POISE_FPS_MAX))
        return poise_error_set(err, "fit: frame rate %g outside [%g, %g] frames/s", opt.fps,
                               POISE_FPS_MIN, POISE_FPS_MAX);
    if (opt.neutral_end > opt.neutral_first &&
        (opt.neutral_first < 0 || opt.neutral_first >= nframes))
        return poise_error_set(err, "fit: the neutral stance starts at frame %d, outside 0..%d",
                               opt.neutral_first, nframes - 1);
    if (opt.neutral_end > opt.neutral_first && !(opt.fit_placements && opt.fit_proportions))
        return poise_error_set(err, "fit: the neutral stance needs the joint calibration of "
                                    "placements and proportions (both on)");
    tracks_fit T;
    memset(&T, 0, sizeof T);
    T.det = det, T.cams = cameras, T.ncam = ncameras, T.ntags = ntags, T.nframes = nframes;
    T.opt = &opt;
    T.track_tolerance = 1e-7;
    T.nominal = tags;
    T.tags = malloc(sizeof *T.tags * (size_t)(ntags > 0 ? ntags : 1));
    T.det_tag = malloc(sizeof *T.det_tag * (size_t)(ndet > 0 ? ndet : 1));
    T.first = calloc((size_t)nframes, sizeof *T.first);
    T.count = calloc((size_t)nframes, sizeof *T.count);
    T.order = malloc(sizeof *T.order * (size_t)(ndet > 0 ? ndet : 1));
    poise_pose *poses = calloc((size_t)nframes, sizeof *poses);
    unsigned char *flagged = calloc((size_t)nframes, 1);
    int rc = -1;
    if (!T.tags || !T.det_tag || !T.first || !T.count || !T.order || !poses || !flagged) {
        poise_error_set(err, "fit: out of memory");
        goto done;
    }
    if (ntags > 0) memcpy(T.tags, tags, sizeof *T.tags * (size_t)ntags);
    if (validate(&T, ndet, err)) goto done;
    T.hold_neck_twist = 1;
    for (int t = 0; t < ntags; t++)
        if (tags[t].joint == POISE_NECK) T.hold_neck_twist = 0;
    if (opt.body)
        T.body = *opt.body;
    else if (poise_body_init(&T.body, opt.height, err))
        goto done;
    /* Detections by frame (counting sort, stable). */
    long maxc = 0;
    for (long d = 0; d < ndet; d++)
        T.count[det[d].frame]++;
    for (int f = 1; f < nframes; f++)
        T.first[f] = T.first[f - 1] + T.count[f - 1];
    {
        long *fill = calloc((size_t)nframes, sizeof *fill);
        if (!fill) {
            poise_error_set(err, "fit: out of memory");
            goto done;
        }
        for (long d = 0; d < ndet; d++)
            T.order[T.first[det[d].frame] + fill[det[d].frame]++] = d;
        free(fill);
    }
    for (int f = 0; f < nframes; f++) {
        if (T.count[f] > maxc) maxc = T.count[f];
        flagged[f] = 4 * T.count[f] < opt.min_corners;
        res->nflagged += flagged[f];
    }
    if (res->nflagged == nframes) {
        poise_error_set(err, "fit: no frame has %d observed corners (the most: %ld)",
                        opt.min_corners, 4 * maxc);
        goto done;
    }
    T.corners = malloc(sizeof *T.corners * (size_t)(4 * maxc));
    T.corners2 = malloc(sizeof *T.corners2 * (size_t)(4 * maxc));
    if (!T.corners || !T.corners2) {
        poise_error_set(err, "fit: out of memory");
        goto done;
    }
    long iters = 0;
    const int calibrating = opt.fit_placements || opt.fit_proportions;
    const int passes = calibrating ? (opt.calibration_passes > 1 ? opt.calibration_passes : 1) : 0;
    const int smoothing = opt.smooth_clip && opt.smoothness > 0;
    stage_meter meter = {&opt, 0, 2 * passes + 1 + smoothing};
    if (calibrating) {
        double tc = fit_now_s();
        for (int r = 0; r < passes; r++) {
            stage(&meter, "tracking");
            if (tracks_track_pass(&T, poses, flagged, r > 0, &iters, err)) goto done;
            T.pass = r;
            stage(&meter, "calibrating");
            if (tracks_calibrate(&T, poses, flagged, err)) goto done;
            if (opt.fit_proportions && tracks_restate_height(&T.body, err)) goto done;
        }
        res->calibration_time_s = fit_now_s() - tc;
        res->neutral_frames_used = T.neutral_used;
        iters = 0;
    }
    stage(&meter, "tracking");
    /* The clip smoother solves every frame again, jointly: the last pass only
     * has to bring each frame into its basin. Stopping its solves once a step
     * gains under 0.01 % (1e-7 before): studio4 with a saved subject 0.78 ->
     * 0.73 s at 10 frames/s, 2.41 -> 2.28 s on the test's dropped take at 30;
     * MPJPE unchanged to the printed digit on those six takes, mono and the
     * bench, hard 65.25 -> 65.23 mm. The calibration passes keep 1e-7: the
     * poses they hand the calibration decide its basin. */
    if (smoothing && nframes - res->nflagged >= 3) T.track_tolerance = 1e-4; /* it smooths 3+ */
    if (tracks_track_pass(&T, poses, flagged, calibrating, &iters, err)) goto done;
    res->bridged_joint_frames = tracks_bridge_unseen_joints(&T, poses, flagged);
    if (res->bridged_joint_frames < 0) {
        poise_error_set(err, "fit: out of memory");
        goto done;
    }
    tracks_bridge(&T, poses, flagged);
    if (smoothing) {
        stage(&meter, "smoothing");
        if (tracks_smooth_clip(&T, poses, flagged, err)) goto done;
    }
    if (measure(&T, poses, flagged, res, err)) goto done;
    stages_done(&meter);
    res->body = T.body;
    res->nframes = nframes;
    res->poses = poses, poses = NULL;
    res->flagged = flagged, flagged = NULL;
    res->ntags = ntags;
    res->tags = T.tags, T.tags = NULL;
    res->ncameras = ncameras;
    res->mean_iterations = (double)iters / (nframes - res->nflagged);
    res->time_s = fit_now_s() - t0;
    rc = 0;
done:
    free(T.tags), free(T.det_tag), free(T.first), free(T.count), free(T.order), free(T.corners);
    free(T.corners2);
    free(poses), free(flagged);
    if (rc) poise_fit_tracks_result_free(res);
    return rc;
}
