/* poise_fit_tracks: the canonical body fitted to AprilTag corners seen by 1..N
 * cameras (fit/poise/fit.h). Stages: validation, per-frame initialisation from
 * the tags seen (homography pose of each tag in each camera -> 3-D corners ->
 * marker fit), a first tracking pass with the nominal placements, subject
 * calibration of the tag placements on a spread of frames (alternating pose
 * solves and per-tag placement solves), the final tracking pass, bridging of
 * frames with too few observations, and the reprojection metrics. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit_util.h"
#include "poise/camera.h"
#include "poise/fit.h"
#include "poise/fit_ceres.h"
#include "poise/homography.h"
#include "poise/tracks.h"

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
static poise_vec3 tag_corner(double s, int c) {
    static const double sx[4] = {-1, 1, 1, -1}, sy[4] = {1, 1, -1, -1};
    return poise_v3(0.5 * s * sx[c], 0.5 * s * sy[c], 0);
}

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

static int frame_corners(const tracks_fit *T, int f, poise_ceres_corner *out) {
    int n = 0;
    for (long k = T->first[f]; k < T->first[f] + T->count[f]; k++) {
        long d = T->order[k];
        const poise_fit_tag *tag = &T->tags[T->det_tag[d]];
        for (int c = 0; c < 4; c++) {
            out[n].camera = T->det[d].camera;
            out[n].joint = tag->joint;
            out[n].local = poise_xform_apply(tag->pose, tag_corner(tag->size, c));
            out[n].px[0] = T->det[d].corners[c][0];
            out[n].px[1] = T->det[d].corners[c][1];
            n++;
        }
    }
    return n;
}

/* Appends frame f's corners at out + n, each labelled `index` in frame_of
 * (the frame's place in a multi-frame problem). Returns the new count. */
static int append_frame_corners(const tracks_fit *T, int f, int index, poise_ceres_corner *out,
                                int *frame_of, int n) {
    int m = frame_corners(T, f, out + n);
    for (int q = 0; q < m; q++)
        frame_of[n + q] = index;
    return n + m;
}

/* opt->threads, 0 meaning every core. */
static int worker_threads(const tracks_fit *T) {
    return T->opt->threads > 0 ? T->opt->threads : fit_cores();
}

/* The second-difference weight at the clip's frame rate: smoothness is per
 * (1/30 s)^2 of acceleration, so it scales with (fps / 30)^2. */
static double smoothness_weight(const tracks_fit *T) {
    double rate = T->opt->fps / 30.0;
    return T->opt->smoothness * rate * rate;
}

/* The clip smoother's bridge of a gap every camera missed
 * (poise_ceres_smooth_corners; docs/fitting.md, fit10): minimum jerk with
 * time scale GAP_JERK_S (a gap much shorter is bridged nearly as a quintic,
 * a much longer one nearly as a cubic, which cannot overshoot on the ends'
 * accelerations), the second difference dropped on the observed frames
 * within GAP_EDGE_S of it. studio4 at 30 frames/s, 30 % dropped and three
 * 10-frame gaps, saved subject: the gaps' frames 10.3 -> 5.5 mm (MPJPE 1.18
 * -> 0.98 mm; 0.1 s: 6.0 mm; no edges: 8.3 mm). At 10 frames/s, edges of
 * 0.2 s took a 1 s gap in a turn from 187 to 265 mm: frames that far apart do
 * not show its acceleration. */
#define GAP_JERK_S (1.0 / 3.0)
#define GAP_EDGE_S (1.0 / 15.0)
static double gap_jerk_weight(const tracks_fit *T) {
    return smoothness_weight(T) * T->opt->fps * GAP_JERK_S;
}
static int gap_edge_frames(const tracks_fit *T) {
    return (int)lround(T->opt->fps * GAP_EDGE_S);
}

/* ---- initialisation from the tags seen ---- */

/* World positions of the 4 corners of one detection from its homography: the
 * tag plane (x, y) maps to undistorted normalised image coordinates by H ~ [r1 r2
 * t]; the corner in the camera frame is lambda H (x, y, 1) with lambda fixed by
 * |r1| = |r2| = 1. Depth is as good as the tag's apparent size allows. */
static int detection_corners_3d(const tracks_fit *T, long d, poise_vec3 out[4]) {
    const poise_fit_detection *D = &T->det[d];
    const poise_camera *cam = &T->cams[D->camera];
    const poise_fit_tag *tag = &T->tags[T->det_tag[d]];
    double src[4][2], dst[4][2], H[9];
    for (int c = 0; c < 4; c++) {
        poise_vec2 xd =
            poise_camera_pixel_to_distorted(cam, (poise_vec2){D->corners[c][0], D->corners[c][1]});
        poise_vec2 xn;
        poise_camera_undistort(cam, xd, &xn);
        poise_vec3 X = tag_corner(tag->size, c);
        src[c][0] = X.x, src[c][1] = X.y, dst[c][0] = xn.x, dst[c][1] = xn.y;
    }
    if (poise_homography_4pt(src, dst, H)) return -1;
    double n1 = sqrt(H[0] * H[0] + H[3] * H[3] + H[6] * H[6]);
    double n2 = sqrt(H[1] * H[1] + H[4] * H[4] + H[7] * H[7]);
    double lambda = 2.0 / (n1 + n2);
    if (H[8] * lambda < 0) lambda = -lambda; /* in front of the camera */
    poise_mat3 Rt = poise_mat3_transpose(cam->R);
    for (int c = 0; c < 4; c++) {
        poise_vec3 X = tag_corner(tag->size, c);
        poise_vec3 pc = poise_v3(lambda * (H[0] * X.x + H[1] * X.y + H[2]),
                                 lambda * (H[3] * X.x + H[4] * X.y + H[5]),
                                 lambda * (H[6] * X.x + H[7] * X.y + H[8]));
        out[c] = poise_mat3_apply(Rt, poise_v3_sub(pc, cam->t));
    }
    return 0;
}

/* Pose of frame f from its tags alone: 3-D corners (averaged over the cameras
 * that saw each tag), the root by rigid alignment of those corners with the rest
 * pose (best of four headings), then a marker fit of the whole body. */
static int init_frame(tracks_fit *T, int f, poise_pose *pose, poise_error *err) {
    int ntag = T->ntags;
    poise_vec3 *sum = calloc((size_t)ntag * 4, sizeof *sum);
    int *seen = calloc((size_t)ntag, sizeof *seen);
    poise_ceres_marker *m = malloc(sizeof *m * (size_t)ntag * 4);
    poise_vec3 *y = malloc(sizeof *y * (size_t)ntag * 4),
               *src = malloc(sizeof *src * (size_t)ntag * 4);
    int rc = -1;
    if (!sum || !seen || !m || !y || !src) {
        poise_error_set(err, "fit: out of memory");
        goto done;
    }
    for (long k = T->first[f]; k < T->first[f] + T->count[f]; k++) {
        long d = T->order[k];
        poise_vec3 c3[4];
        if (detection_corners_3d(T, d, c3)) continue;
        int t = T->det_tag[d];
        for (int c = 0; c < 4; c++)
            sum[4 * t + c] = poise_v3_add(sum[4 * t + c], c3[c]);
        seen[t]++;
    }
    int n = 0;
    poise_pose rest;
    poise_pose_rest(&T->body, &rest);
    rest.root_pos = poise_v3(0, 0, 0);
    poise_fk fk;
    poise_fk_compute(&T->body, &rest, &fk);
    poise_vec3 centroid = poise_v3(0, 0, 0);
    for (int t = 0; t < ntag; t++) {
        if (!seen[t]) continue;
        for (int c = 0; c < 4; c++) {
            m[n].joint = T->tags[t].joint;
            m[n].local = poise_xform_apply(T->tags[t].pose, tag_corner(T->tags[t].size, c));
            y[n] = poise_v3_scale(sum[4 * t + c], 1.0 / seen[t]);
            src[n] = poise_xform_apply(fk.joint[m[n].joint], m[n].local);
            centroid = poise_v3_add(centroid, y[n]);
            n++;
        }
    }
    if (n < 4) {
        poise_error_set(err, "fit: frame %d: no tag pose could be computed", f);
        goto done;
    }
    centroid = poise_v3_scale(centroid, 1.0 / n);
    /* Root: rigid alignment of the rest-pose corners (root at the origin) onto
     * the observed ones, from four headings; the lowest cost wins. */
    double best = INFINITY;
    poise_xform root = poise_xform_identity();
    for (int h = 0; h < 4; h++) {
        poise_xform X;
        X.rot = poise_quat_about(1, h * 0.5 * POISE_PI);
        X.pos = poise_v3_sub(centroid, poise_v3(0, 0.2, 0));
        poise_ceres_summary s;
        if (poise_ceres_rigid_align(src, y, NULL, n, &X, &s, NULL)) continue;
        if (s.final_cost < best) best = s.final_cost, root = X;
    }
    *pose = rest;
    pose->root_rot = root.rot;
    pose->root_pos = root.pos;
    poise_ceres_options o;
    poise_ceres_options_default(&o);
    o.max_iterations = 100;
    o.cold_start = 1;
    rc = poise_ceres_fit_markers(&T->body, m, NULL, n, y, NULL, &o, pose, NULL, NULL, err);
done:
    free(sum), free(seen), free(m), free(y), free(src);
    return rc;
}

/* ---- tracking ---- */

/* Solves frame f from *pose (in/out). prev1/prev2 for smoothness may be NULL. */
static int solve_frame(tracks_fit *T, poise_ceres_corner *buf, int f, const poise_pose *prev1,
                       const poise_pose *prev2, int cold, poise_pose *pose, signed char *held,
                       int *iterations, poise_error *err) {
    int n = frame_corners(T, f, buf);
    poise_ceres_options o;
    poise_ceres_options_default(&o);
    o.max_iterations = cold ? 100 : T->opt->max_iterations;
    o.cold_start = cold;
    o.hold_neck_twist = T->hold_neck_twist;
    o.function_tolerance = cold ? 1e-7 : T->track_tolerance;
    poise_ceres_summary s;
    if (poise_ceres_fit_corners(&T->body, T->cams, buf, n, T->opt->huber_px, prev1, prev2,
                                smoothness_weight(T), &o, pose, held, &s, err))
        return poise_error_prefix(err, "frame %d", f);
    if (iterations) *iterations += s.iterations;
    return 0;
}

static double frame_rms(tracks_fit *T, poise_ceres_corner *buf, int f, const poise_pose *pose) {
    int n = frame_corners(T, f, buf);
    poise_fk fk;
    poise_fk_compute(&T->body, pose, &fk);
    double ss = 0;
    for (int i = 0; i < n; i++) {
        double px[2];
        poise_vec3 w = poise_xform_apply(fk.joint[buf[i].joint], buf[i].local);
        poise_camera_project(&T->cams[buf[i].camera], w, px, NULL);
        ss += (px[0] - buf[i].px[0]) * (px[0] - buf[i].px[0]) +
              (px[1] - buf[i].px[1]) * (px[1] - buf[i].px[1]);
    }
    return n ? sqrt(ss / n) : INFINITY;
}

/* Joints whose subtree holds a tag detected in frame f: bit j set. A joint's
 * angles move only the segments below it, so the others are unobserved in f. */
_Static_assert(POISE_JOINT_COUNT <= 32, "seen_joints: one bit per joint in an unsigned");
static unsigned seen_joints(const tracks_fit *T, int f) {
    unsigned seen = 0;
    for (long k = T->first[f]; k < T->first[f] + T->count[f]; k++)
        for (int a = T->tags[T->det_tag[T->order[k]]].joint; a >= 0; a = poise_joint_parent(a))
            seen |= 1u << a;
    return seen;
}

/* poses[f - 2] for frame f's smoothness prediction 2 x[f-1] - x[f-2], with
 * the joints nobody sees in f at poses[f - 1]'s angles: zero velocity. */
static poise_pose two_back_unseen_held(const tracks_fit *T, const poise_pose *poses, int f) {
    unsigned seen = seen_joints(T, f);
    poise_pose p2 = poses[f - 2];
    for (int j = 1; j < POISE_JOINT_COUNT; j++)
        if (!(seen >> j & 1))
            for (int axis = 0; axis < 3; axis++) {
                int d = poise_joint_dof(j, axis);
                if (d >= 6) p2.angle[d - 6] = poses[f - 1].angle[d - 6];
            }
    return p2;
}

/* One pass over every frame in order. Frames with too few corners are skipped
 * (flagged); the first good frame and the first after a gap of more than 3
 * frames are initialised from their tags, and the last pose and (have_prior)
 * the frame's pose from an earlier pass compete with that start: the best
 * reprojection wins. The smoothness prediction holds unobserved joints at the
 * previous frame instead of extrapolating them (a hand out of view keeps
 * still rather than swing on). */
static int track_frames(tracks_fit *T, poise_ceres_corner *buf, poise_pose *poses,
                        const unsigned char *flagged, int have_prior, int from, int to, long *iters,
                        poise_error *err) {
    int last = -1, prev_ok = 0;
    signed char held[POISE_DOF_COUNT] = {0};
    for (int f = from; f < to; f++) {
        if (flagged[f]) {
            prev_ok = 0;
            continue;
        }
        int it = 0;
        if (last < 0 || f - last > 3) {
            poise_pose a, prior = poses[f];
            if (init_frame(T, f, &a, err)) return -1;
            memset(held, 0, sizeof held);
            if (solve_frame(T, buf, f, NULL, NULL, 1, &a, held, &it, err)) return -1;
            double best = frame_rms(T, buf, f, &a);
            for (int c = 0; c < 2; c++) {
                if (c == 0 ? last < 0 : !have_prior) continue;
                poise_pose b = c == 0 ? poses[last] : prior;
                signed char hb[POISE_DOF_COUNT] = {0};
                if (solve_frame(T, buf, f, NULL, NULL, 1, &b, hb, &it, err)) return -1;
                double rb = frame_rms(T, buf, f, &b);
                if (rb < best) best = rb, a = b, memcpy(held, hb, sizeof held);
            }
            poses[f] = a;
            prev_ok = 1;
        } else {
            poses[f] = poses[last];
            int smooth = prev_ok >= 2 && last == f - 1;
            poise_pose p2;
            if (smooth) p2 = two_back_unseen_held(T, poses, f);
            if (solve_frame(T, buf, f, smooth ? &poses[f - 1] : NULL, smooth ? &p2 : NULL, 0,
                            &poses[f], held, &it, err))
                return -1;
            prev_ok = last == f - 1 ? prev_ok + 1 : 1;
        }
        *iters += it;
        last = f;
    }
    return 0;
}

/* The clip's two halves tracked side by side, each from its own first
 * frame (initialised from its tags like the frame after a gap); a clip
 * shorter than TRACK_HALF_MIN frames in one piece. The same halves for any
 * number of threads, so the same result. */
enum { TRACK_HALF_MIN = 120 };
typedef struct track_half {
    tracks_fit *T;
    poise_ceres_corner *buf;
    poise_pose *poses;
    const unsigned char *flagged;
    int have_prior, from, to;
    long iters;
    poise_error err;
} track_half;

static int track_half_task(void *ctx, int i) {
    track_half *h = &((track_half *)ctx)[i];
    return track_frames(h->T, h->buf, h->poses, h->flagged, h->have_prior, h->from, h->to,
                        &h->iters, &h->err);
}

/* After the halves: the second half's first frames again, warm from the
 * first half's last ones as one pass over the clip would track them, until a
 * frame comes out where the second half had it (every DOF within
 * SEAM_AGREE): from there on the two agree. The second half's own start,
 * from its tags only, can take another basin (mono, one camera: MPJPE 5.77
 * -> 6.67 mm without this, 6.18 mm with it, 5.77 mm in one piece; studio4
 * unchanged). Stops at a flagged frame. */
#define SEAM_AGREE 1e-3
static int repair_seam(tracks_fit *T, poise_pose *poses, const unsigned char *flagged, int mid,
                       long *iters, poise_error *err) {
    signed char held[POISE_DOF_COUNT] = {0};
    for (int f = mid; f < T->nframes && !flagged[f] && !flagged[f - 1]; f++) {
        poise_pose x = poses[f - 1], p2;
        int smooth = f >= 2 && !flagged[f - 2];
        if (smooth) p2 = two_back_unseen_held(T, poses, f);
        int it = 0;
        if (solve_frame(T, T->corners, f, smooth ? &poses[f - 1] : NULL, smooth ? &p2 : NULL, 0, &x,
                        held, &it, err))
            return -1;
        *iters += it;
        double a[POISE_DOF_COUNT], b[POISE_DOF_COUNT], worst = 0;
        poise_pose_to_dofs(&x, a), poise_pose_to_dofs(&poses[f], b);
        for (int d = 0; d < POISE_DOF_COUNT; d++)
            worst = fmax(worst, fabs(a[d] - b[d]));
        poses[f] = x;
        if (worst < SEAM_AGREE) break;
    }
    return 0;
}

static int track_pass(tracks_fit *T, poise_pose *poses, const unsigned char *flagged,
                      int have_prior, long *iters, poise_error *err) {
    if (T->nframes < TRACK_HALF_MIN)
        return track_frames(T, T->corners, poses, flagged, have_prior, 0, T->nframes, iters, err);
    track_half h[2];
    memset(h, 0, sizeof h);
    int mid = T->nframes / 2;
    for (int i = 0; i < 2; i++) {
        h[i].T = T, h[i].poses = poses, h[i].flagged = flagged, h[i].have_prior = have_prior;
        h[i].from = i ? mid : 0, h[i].to = i ? T->nframes : mid;
    }
    h[0].buf = T->corners, h[1].buf = T->corners2;
    if (fit_parallel_for(2, worker_threads(T), track_half_task, h)) {
        *err = h[0].err.message[0] ? h[0].err : h[1].err;
        return -1;
    }
    *iters += h[0].iters + h[1].iters;
    return repair_seam(T, poses, flagged, mid, iters, err);
}

/* Frames without a solve: interpolated between the nearest solved frames (root
 * slerp, position and angles linear), held at the clip's ends. A cubic through
 * the motion's velocity at both ends did worse (studio4 at 10 frames/s, three
 * 10-frame gaps: MPJPE 8.1 vs 7.5 mm, max 258 mm: frame-to-frame noise in the
 * end velocities, times the gap's length). */
static void bridge(tracks_fit *T, poise_pose *poses, const unsigned char *flagged) {
    for (int f = 0; f < T->nframes; f++) {
        if (!flagged[f]) continue;
        int a = f - 1, b = f + 1;
        while (a >= 0 && flagged[a])
            a--;
        while (b < T->nframes && flagged[b])
            b++;
        if (a < 0 && b >= T->nframes) continue;
        if (a < 0) {
            poses[f] = poses[b];
        } else if (b >= T->nframes) {
            poses[f] = poses[a];
        } else {
            double u = (double)(f - a) / (b - a);
            poise_pose *p = &poses[f];
            p->root_pos = poise_v3_lerp(poses[a].root_pos, poses[b].root_pos, u);
            p->root_rot = poise_quat_slerp(poses[a].root_rot, poses[b].root_rot, u);
            for (int i = 0; i < POISE_ANGLE_COUNT; i++)
                p->angle[i] = (1 - u) * poses[a].angle[i] + u * poses[b].angle[i];
        }
    }
}

/* A joint's angles move only the segments below it, so in a frame where no tag
 * of its subtree was detected they are unobserved: tracking leaves them to the
 * smoothness prediction, which extrapolates (a hand unseen for 5 frames at 10
 * frames/s swung 70 degrees past the truth on studio4). Those runs are replaced
 * by linear interpolation between the nearest frames that saw the subtree (held
 * at the clip's ends). Returns the number of (joint, frame) pairs bridged, -1 when out of memory.
 */
static long bridge_unseen_joints(tracks_fit *T, poise_pose *poses, const unsigned char *flagged) {
    unsigned *mask = malloc(sizeof *mask * (size_t)T->nframes);
    int *prev = malloc(sizeof *prev * (size_t)T->nframes),
        *next = malloc(sizeof *next * (size_t)T->nframes);
    long bridged = 0;
    if (!mask || !prev || !next) {
        free(mask), free(prev), free(next);
        return -1;
    }
    /* Flagged frames are not solved (their poses are filled later by bridge()),
     * so they count as unseen here whatever they detected. */
    for (int f = 0; f < T->nframes; f++)
        mask[f] = flagged[f] ? 0u : seen_joints(T, f);
    for (int j = 1; j < POISE_JOINT_COUNT; j++) {
        if (poise_joint_dof_count(j) < 1) continue;
        unsigned bit = 1u << j;
        /* Nearest frame at or before / at or after f that saw the subtree. */
        for (int f = 0, last = -1; f < T->nframes; f++)
            prev[f] = (mask[f] & bit) ? (last = f) : last;
        for (int f = T->nframes - 1, last = -1; f >= 0; f--)
            next[f] = (mask[f] & bit) ? (last = f) : last;
        if (prev[T->nframes - 1] < 0) continue; /* never seen: the damping held it */
        for (int f = 0; f < T->nframes; f++) {
            if ((mask[f] & bit) || flagged[f]) continue;
            int a = prev[f], b = next[f];
            double u = a < 0 ? 1.0 : b < 0 ? 0.0 : (double)(f - a) / (b - a);
            const poise_pose *pa = &poses[a < 0 ? b : a], *pb = &poses[b < 0 ? a : b];
            for (int axis = 0; axis < 3; axis++) {
                int d = poise_joint_dof(j, axis);
                if (d < 6) continue; /* the joint has no DOF about this axis */
                poses[f].angle[d - 6] = (1 - u) * pa->angle[d - 6] + u * pb->angle[d - 6];
            }
            bridged++;
        }
    }
    free(mask), free(prev), free(next);
    return bridged;
}

/* ---- the clip smoother ---- */

/* SMOOTH_SEAM frames each side of the halves' seam are smoothed again. Its
 * length hardly matters: against one chain over the whole clip the joints
 * differed by at most 2.2 mm with 60 each side and 0.7 mm with 20 (studio4 at
 * 10 frames/s, 30 % dropped, saved subject; the rest is where the runs start,
 * not the seam), and a clip of 236 frames smooths 10 % faster with 20. */
enum { SMOOTH_RUN = 120, SMOOTH_STEP = 100, SMOOTH_SEAM = 20 };

/* One chain of runs: its scratch buffers, and the clip's frames it smooths. */
typedef struct smooth_chain {
    tracks_fit *T;
    poise_pose *poses; /* poses[f - pose0] is clip frame f's */
    int pose0;
    int from, end; /* runs start at from and stop at end (exclusive) */
    int lo;        /* frames before from that may be held: from - 2 >= lo */
    int hold_end;  /* hold the last 2 frames before end as given */
    const int *first_seen, *last_seen;
    poise_ceres_corner *corners;
    int *frame_of;
    unsigned char *hold;
    poise_error err;
} smooth_chain;

static int smooth_chain_alloc(smooth_chain *c, tracks_fit *T, long maxn) {
    memset(c, 0, sizeof *c);
    c->T = T;
    c->corners = malloc(sizeof *c->corners * (size_t)(maxn > 0 ? maxn : 1));
    c->frame_of = malloc(sizeof *c->frame_of * (size_t)(maxn > 0 ? maxn : 1));
    c->hold = malloc((size_t)(SMOOTH_RUN + 4) * POISE_DOF_COUNT);
    return c->corners && c->frame_of && c->hold ? 0 : -1;
}

static void smooth_chain_free(smooth_chain *c) {
    free(c->corners), free(c->frame_of), free(c->hold);
}

/* Runs of SMOOTH_RUN frames from c->from, each held at the 2 frames before it,
 * up to c->end. */
static int smooth_chain_run(smooth_chain *c) {
    tracks_fit *T = c->T;
    poise_ceres_options o;
    poise_ceres_options_default(&o);
    o.max_iterations = 50;
    o.function_tolerance = 1e-7;
    o.hold_neck_twist = T->hold_neck_twist;
    for (int s = c->from; s < c->end; s += SMOOTH_STEP) {
        int a = s - c->lo >= 2 ? s - 2 : c->lo,
            e = s + SMOOTH_RUN < c->end ? s + SMOOTH_RUN : c->end;
        int k = e - a, n = 0;
        memset(c->hold, 0, (size_t)k * POISE_DOF_COUNT);
        for (int f = a; f < e; f++) {
            n = append_frame_corners(T, f, f - a, c->corners, c->frame_of, n);
            unsigned char *h = c->hold + (size_t)(f - a) * POISE_DOF_COUNT;
            if (c->hold_end && e == c->end && f >= e - 2) {
                memset(h, 1, POISE_DOF_COUNT);
                continue;
            }
            for (int j = 1; j < POISE_JOINT_COUNT; j++) {
                if (f >= c->first_seen[j] && f <= c->last_seen[j]) continue;
                for (int axis = 0; axis < 3; axis++) {
                    int d = poise_joint_dof(j, axis);
                    if (d >= 6) h[d] = 1;
                }
            }
        }
        if (poise_ceres_smooth_corners(&T->body, T->cams, c->corners, c->frame_of, n, k, s - a,
                                       c->hold, T->opt->huber_px, smoothness_weight(T),
                                       gap_jerk_weight(T), gap_edge_frames(T), &o,
                                       c->poses + (a - c->pose0), NULL, &c->err))
            return -1;
        if (e == c->end) break;
    }
    return 0;
}

static int smooth_chain_task(void *ctx, int i) {
    return smooth_chain_run(&((smooth_chain *)ctx)[i]);
}

/* Frames [first, last] (the first and the last solved frame) in runs of
 * SMOOTH_RUN, each starting SMOOTH_STEP after the last and held at the two
 * frames before it, so a run's last frames are solved again with the next
 * run's frames after them. Every corner of those frames counts, a flagged
 * frame's few included (it stays flagged). A joint's angles stay as bridged
 * before the first and after the last frame that saw its subtree (smoothness
 * alone would carry its last velocity on). A clip longer than SMOOTH_RUN +
 * SMOOTH_STEP frames (three runs) is smoothed as two halves side by side (the
 * second held at the frame-by-frame poses before it), then the 2 x
 * SMOOTH_SEAM frames round the seam again, held at both ends: the same result
 * for any number of threads. */
static int smooth_clip(tracks_fit *T, poise_pose *poses, const unsigned char *flagged,
                       poise_error *err) {
    int first = 0, last = T->nframes - 1;
    while (first < T->nframes && flagged[first])
        first++;
    while (last >= 0 && flagged[last])
        last--;
    if (last - first < 2) return 0;
    int first_seen[POISE_JOINT_COUNT], last_seen[POISE_JOINT_COUNT];
    long maxn = 0;
    for (int f = first; f <= last; f++)
        maxn = 4 * T->count[f] > maxn ? 4 * T->count[f] : maxn;
    maxn *= SMOOTH_RUN + 4;
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        first_seen[j] = T->nframes, last_seen[j] = -1;
    for (int f = first; f <= last; f++) {
        unsigned seen = seen_joints(T, f);
        for (int j = 0; j < POISE_JOINT_COUNT; j++)
            if (seen >> j & 1) {
                if (first_seen[j] > f) first_seen[j] = f;
                last_seen[j] = f;
            }
    }
    int halves = last + 1 - first > SMOOTH_RUN + SMOOTH_STEP;
    smooth_chain c[2];
    memset(c, 0, sizeof c);
    poise_pose *second = NULL;
    int rc = smooth_chain_alloc(&c[0], T, maxn) || (halves && smooth_chain_alloc(&c[1], T, maxn));
    int mid = first + (last + 1 - first) / 2;
    if (!rc && halves) rc = !(second = malloc(sizeof *second * (size_t)(last + 1 - (mid - 2))));
    if (rc) {
        rc = poise_error_set(err, "fit: out of memory");
        goto done;
    }
    for (int i = 0; i < 1 + halves; i++) {
        c[i].poses = poses, c[i].first_seen = first_seen, c[i].last_seen = last_seen;
        c[i].from = c[i].lo = first, c[i].end = last + 1;
    }
    if (halves) {
        /* The second half on its own copy (the first half's runs move the
         * frames it is held at), indexed by clip frame. */
        memcpy(second, poses + mid - 2, sizeof *second * (size_t)(last + 1 - (mid - 2)));
        c[0].end = mid;
        c[1].poses = second, c[1].pose0 = mid - 2, c[1].from = mid, c[1].lo = mid - 2;
    }
    if (fit_parallel_for(1 + halves, worker_threads(T), smooth_chain_task, c)) {
        *err = c[0].err.message[0] ? c[0].err : c[1].err;
        rc = -1;
        goto done;
    }
    if (halves) {
        memcpy(poses + mid, second + 2, sizeof *poses * (size_t)(last + 1 - mid));
        /* The seam: held at the first half's frames before it and the second
         * half's at its end. */
        c[0].from = mid - SMOOTH_SEAM, c[0].lo = first;
        c[0].end = mid + SMOOTH_SEAM < last + 1 ? mid + SMOOTH_SEAM : last + 1;
        c[0].hold_end = c[0].end < last + 1;
        if (smooth_chain_run(&c[0])) {
            *err = c[0].err;
            rc = -1;
        }
    }
done:
    smooth_chain_free(&c[0]), smooth_chain_free(&c[1]);
    free(second);
    return rc;
}

/* ---- calibration of the tag placements ---- */

static int calibrate_placements(tracks_fit *T, const int *frames, int k, poise_pose *poses,
                                poise_error *err) {
    long max_obs = 0;
    for (int i = 0; i < k; i++)
        max_obs += 4 * T->count[frames[i]];
    int *cam = malloc(sizeof *cam * (size_t)max_obs);
    poise_xform *jw = malloc(sizeof *jw * (size_t)max_obs);
    poise_vec3 *tc = malloc(sizeof *tc * (size_t)max_obs);
    double(*px)[2] = malloc(sizeof *px * (size_t)max_obs);
    poise_fk *fk = malloc(sizeof *fk * (size_t)k);
    int rc = 0;
    if (!cam || !jw || !tc || !px || !fk) {
        rc = poise_error_set(err, "fit: out of memory");
        goto done;
    }
    for (int i = 0; i < k; i++)
        poise_fk_compute(&T->body, &poses[i], &fk[i]);
    for (int t = 0; t < T->ntags && !rc; t++) {
        int n = 0;
        for (int i = 0; i < k; i++) {
            int f = frames[i];
            for (long q = T->first[f]; q < T->first[f] + T->count[f]; q++) {
                long d = T->order[q];
                if (T->det_tag[d] != t) continue;
                for (int c = 0; c < 4; c++) {
                    cam[n] = T->det[d].camera;
                    jw[n] = fk[i].joint[T->tags[t].joint];
                    tc[n] = tag_corner(T->tags[t].size, c);
                    px[n][0] = T->det[d].corners[c][0], px[n][1] = T->det[d].corners[c][1];
                    n++;
                }
            }
        }
        if (n < 8) continue; /* seen in fewer than 2 calibration frames: keep nominal */
        if (poise_ceres_fit_placement(T->cams, cam, jw, tc, (const double(*)[2])px, n,
                                      T->opt->huber_px, &T->tags[t].pose, err))
            rc = poise_error_prefix(err, "tag %d", T->tags[t].id);
    }
done:
    free(cam), free(jw), free(tc), free(px), free(fk);
    return rc;
}

/* Up to `want` frames of [from, to) that are not flagged, spread evenly (the
 * first and the last such frame included), in order, into out. Returns how many. */
static int spread_frames(const unsigned char *flagged, int from, int to, int want, int *out) {
    int good = 0, n = 0;
    for (int f = from; f < to; f++)
        good += !flagged[f];
    if (want > good) want = good;
    for (int f = from, g = 0; f < to && n < want; f++) {
        if (flagged[f]) continue;
        int pick = want > 1 ? (int)((double)n * (good - 1) / (want - 1) + 0.5) : 0;
        if (g++ == pick) out[n++] = f;
    }
    return n;
}

/* Up to `want` unflagged frames chosen for the variety of their poses:
 * farthest-point sampling in joint-angle space (the root's position and
 * heading do not calibrate anything), from the first unflagged frame; into
 * out in frame order. Returns how many, or -1 out of memory. Evenly spread
 * frames gave a clip's idle, walk and turn as many frames as its range of
 * motion, whose few frames of neck flexion and arm abduction are what tell a
 * bone's length from its child's tags sliding along it (see docs/fitting.md,
 * "Calibration frames chosen for variety"). */
static int diverse_frames(const poise_pose *poses, const unsigned char *flagged, int nframes,
                          int want, int *out) {
    double *d = malloc(sizeof *d * (size_t)nframes);
    unsigned char *taken = calloc((size_t)nframes, 1);
    int n = 0;
    if (!d || !taken) {
        free(d), free(taken);
        return -1;
    }
    int next = -1;
    for (int f = 0; f < nframes && next < 0; f++)
        if (!flagged[f]) next = f;
    for (int f = 0; f < nframes; f++)
        d[f] = INFINITY;
    while (next >= 0 && n < want) {
        taken[next] = 1, out[n++] = next;
        int best = -1;
        for (int f = 0; f < nframes; f++) {
            if (flagged[f] || taken[f]) continue;
            double ss = 0;
            for (int a = 0; a < POISE_ANGLE_COUNT; a++) {
                double e = poses[f].angle[a] - poses[next].angle[a];
                ss += e * e;
            }
            if (ss < d[f]) d[f] = ss;
            if (best < 0 || d[f] > d[best]) best = f;
        }
        next = best;
    }
    n = 0; /* the chosen frames again, in frame order */
    for (int f = 0; f < nframes; f++)
        if (taken[f]) out[n++] = f;
    free(d), free(taken);
    return n;
}

static int calibrate(tracks_fit *T, poise_pose *poses, const unsigned char *flagged,
                     poise_error *err) {
    int good = 0;
    for (int f = 0; f < T->nframes; f++)
        good += !flagged[f];
    /* The last pass, from a subject already near: more frames (see
     * final_calibration_frames in poise/fit.h). */
    int last_pass = T->pass + 1 >= T->opt->calibration_passes;
    int want =
        T->pass > 0 && last_pass ? T->opt->final_calibration_frames : T->opt->calibration_frames;
    int k = want < good ? want : good;
    if (k < 2) return 0;
    /* Up to 3 frames of the neutral stance (spread over its range) join the
     * spread of the clip's frames. */
    int n0 = T->opt->neutral_first < 0 ? 0 : T->opt->neutral_first;
    int n1 = T->opt->neutral_end < T->nframes ? T->opt->neutral_end : T->nframes;
    int neutral_at[3];
    int nneutral = spread_frames(flagged, n0, n1, 3, neutral_at);
    if (T->opt->neutral_end > T->opt->neutral_first && nneutral == 0)
        return poise_error_set(err,
                               "fit: the neutral stance (frames %d..%d): no frame there has %d "
                               "observed corners",
                               T->opt->neutral_first, T->opt->neutral_end - 1, T->opt->min_corners);
    int kk = k + nneutral;
    int *frames = malloc(sizeof *frames * (size_t)kk);
    poise_pose *cp = malloc(sizeof *cp * (size_t)kk);
    unsigned char *neutral = calloc((size_t)kk, 1);
    if (!frames || !cp || !neutral) {
        free(frames), free(cp), free(neutral);
        return poise_error_set(err, "fit: out of memory");
    }
    if (diverse_frames(poses, flagged, T->nframes, k, frames) < 0) {
        free(frames), free(cp), free(neutral);
        return poise_error_set(err, "fit: out of memory");
    }
    for (int i = 0; i < k; i++)
        cp[i] = poses[frames[i]];
    /* A neutral frame the selection already picked is marked there, not added
     * twice (two pose blocks on the same corners would count them double). */
    int added = 0;
    for (int i = 0; i < nneutral; i++) {
        int at = -1;
        for (int q = 0; q < k && at < 0; q++)
            if (frames[q] == neutral_at[i]) at = q;
        if (at >= 0) {
            neutral[at] = 1;
        } else {
            frames[k + added] = neutral_at[i], cp[k + added] = poses[neutral_at[i]];
            neutral[k + added++] = 1;
        }
    }
    k += added;
    T->neutral_used = nneutral;
    int rc = 0;
    long total = 0;
    for (int i = 0; i < k; i++)
        total += 4 * T->count[frames[i]];
    poise_ceres_corner *all = malloc(sizeof *all * (size_t)total);
    int *frame_of = malloc(sizeof *frame_of * (size_t)total);
    if (!all || !frame_of) rc = poise_error_set(err, "fit: out of memory");
    if (!rc && T->opt->fit_placements && T->opt->fit_proportions) {
        /* One problem: poses, lengths and placements, placements held near the
         * nominal layout (sigma 1.5 cm, 8 deg, against 0.5 px corners: the
         * size of a hand-placed tag's error; a tag shifted round a limb also
         * turns with its surface. On studio4 at 10 frames/s with its range of
         * motion and --neutral: 4 deg gave 1.78 vs 2.31 mm MPJPE at 120
         * frames, but 60 calibration frames were worse than 120 (2.97 vs
         * 1.78 mm, the right forearm 1.9 % long), and a single pass landed
         * in a wrong basin at 90 frames (forearm +9.9 %), which the second
         * pass, from the first one's poses, left (2.41 mm). */
        int *tag_of = malloc(sizeof *tag_of * (size_t)(total > 0 ? total : 1));
        poise_xform *place = malloc(sizeof *place * (size_t)T->ntags);
        poise_xform *nominal = malloc(sizeof *nominal * (size_t)T->ntags);
        if (!tag_of || !place || !nominal) rc = poise_error_set(err, "fit: out of memory");
        int n = 0;
        for (int i = 0; i < k && !rc; i++) {
            int f = frames[i];
            for (long q = T->first[f]; q < T->first[f] + T->count[f]; q++) {
                long d = T->order[q];
                int t = T->det_tag[d];
                for (int c = 0; c < 4; c++, n++) {
                    all[n].camera = T->det[d].camera;
                    all[n].joint = T->tags[t].joint;
                    all[n].local = tag_corner(T->tags[t].size, c);
                    all[n].px[0] = T->det[d].corners[c][0], all[n].px[1] = T->det[d].corners[c][1];
                    frame_of[n] = i, tag_of[n] = t;
                }
            }
        }
        for (int t = 0; t < T->ntags && !rc; t++)
            place[t] = T->tags[t].pose, nominal[t] = T->nominal[t].pose;
        if (!rc) {
            poise_ceres_options o;
            poise_ceres_options_default(&o);
            o.max_iterations = 200; /* studio4 converges in 40-70 */
            o.hold_neck_twist = T->hold_neck_twist;
            /* A pass before the last only has to find the basin the last
             * refines: it stops once a step gains under 0.01 %. From the
             * layout both starts can crawl a near-gauge for 200 steps
             * (studio4 at 30 frames/s, a take with per-tag gaps: the neck
             * and thorax growing as the head tags slid 27 mm down the head,
             * 685 -> 672 over the last 140): 1e-4 there, 1.09 -> 1.13 mm and
             * the fit 2.4x faster; at 10 frames/s the first pass's 88 steps
             * became 13 (the whole fit 25.1 -> 9.4 s). */
            o.function_tolerance = last_pass ? 1e-8 : 1e-4;
            /* The second start only from the layout: a later pass starts from
             * the first one's subject, in its basin (studio4 10 frames/s:
             * calibration 14.1 -> 10.8 s, MPJPE unchanged). */
            o.second_start = T->pass == 0;
            o.threads = T->opt->threads;
            rc = poise_ceres_calibrate_subject(&T->body, T->cams, all, frame_of, tag_of, n, k,
                                               place, nominal, T->ntags, 0.015, 8 * POISE_DEG, 0.5,
                                               T->opt->huber_px, neutral, &o, cp, NULL, err);
        }
        for (int t = 0; t < T->ntags && !rc; t++)
            T->tags[t].pose = place[t];
        free(tag_of), free(place), free(nominal);
        free(frames), free(cp), free(neutral), free(all), free(frame_of);
        return rc;
    }
    for (int r = 0; r < T->opt->calibration_rounds && !rc; r++) {
        if (T->opt->fit_placements) rc = calibrate_placements(T, frames, k, cp, err);
        if (rc) break;
        if (T->opt->fit_proportions) {
            /* Proportions with the poses, placements fixed. The corners' local
             * positions are in their joint frames, so they hold under new lengths. */
            int n = 0;
            for (int i = 0; i < k; i++)
                n = append_frame_corners(T, frames[i], i, all, frame_of, n);
            poise_ceres_options o;
            poise_ceres_options_default(&o);
            o.max_iterations = 30;
            o.function_tolerance = 1e-7;
            o.hold_neck_twist = T->hold_neck_twist;
            rc = poise_ceres_calibrate_bones(&T->body, T->cams, all, frame_of, n, k,
                                             T->opt->huber_px, &o, cp, NULL, err);
        }
        for (int i = 0; i < k && !rc; i++) {
            signed char held[POISE_DOF_COUNT] = {0};
            rc = solve_frame(T, T->corners, frames[i], NULL, NULL, 0, &cp[i], held, NULL, err);
        }
    }
    free(frames), free(cp), free(neutral), free(all), free(frame_of);
    return rc;
}

/* The calibration fits the 16 poise_ceres_calibrated_bones; the rest
 * of the body (the collars' offsets from the chest, the head, hand and foot
 * lengths) stays scaled to the starting height. That height is re-estimated
 * from the calibrated bones, by the median of their ratios to the
 * height-scaled default (robust to one bone calibrating off), and the body is
 * rebuilt at it with the calibrated lengths kept (after each calibration pass,
 * so the next one works with it). The collar offsets matter: on studio4 (a
 * 1.68 m performer, fitted from the 1.70 m default) they sat 1.7 mm high and the
 * clavicles took it; restated (1.683 m), MPJPE 1.26 -> 0.89 mm at 30 frames/s. */
static int restate_height(poise_body *body, poise_error *err) {
    enum { NB = POISE_CERES_CALIBRATED_BONES };
    const int *bones = poise_ceres_calibrated_bones;
    poise_body ref;
    if (poise_body_init(&ref, body->height, err)) return -1;
    double ratio[NB];
    for (int i = 0; i < NB; i++)
        ratio[i] = poise_body_length(body, bones[i]) / poise_body_length(&ref, bones[i]);
    poise_body out;
    if (poise_body_init(&out, body->height * fit_median(ratio, NB), err)) return -1;
    for (int i = 0; i < NB; i++)
        if (poise_body_set_length(&out, bones[i], poise_body_length(body, bones[i]), err))
            return -1;
    *body = out;
    return 0;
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
                    poise_xform_apply(T->tags[t].pose, tag_corner(T->tags[t].size, c));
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
            if (track_pass(&T, poses, flagged, r > 0, &iters, err)) goto done;
            T.pass = r;
            stage(&meter, "calibrating");
            if (calibrate(&T, poses, flagged, err)) goto done;
            if (opt.fit_proportions && restate_height(&T.body, err)) goto done;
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
    if (smoothing) T.track_tolerance = 1e-4;
    if (track_pass(&T, poses, flagged, calibrating, &iters, err)) goto done;
    res->bridged_joint_frames = bridge_unseen_joints(&T, poses, flagged);
    if (res->bridged_joint_frames < 0) {
        poise_error_set(err, "fit: out of memory");
        goto done;
    }
    bridge(&T, poses, flagged);
    if (smoothing) {
        stage(&meter, "smoothing");
        if (smooth_clip(&T, poses, flagged, err)) goto done;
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
