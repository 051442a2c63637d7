/* poise_fit_tracks' tracking: each frame's start from the tags seen, the
 * frame-by-frame passes (two halves side by side, their seam repaired), and
 * the bridging of frames and joints nothing observed (docs/fitting.md, steps
 * 2-4). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit_util.h"
#include "poise/camera.h"
#include "poise/homography.h"
#include "tracks_fit.h"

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
        poise_vec3 X = tracks_tag_corner(tag->size, c);
        src[c][0] = X.x, src[c][1] = X.y, dst[c][0] = xn.x, dst[c][1] = xn.y;
    }
    if (poise_homography_4pt(src, dst, H)) return -1;
    double n1 = sqrt(H[0] * H[0] + H[3] * H[3] + H[6] * H[6]);
    double n2 = sqrt(H[1] * H[1] + H[4] * H[4] + H[7] * H[7]);
    double lambda = 2.0 / (n1 + n2);
    if (H[8] * lambda < 0) lambda = -lambda; /* in front of the camera */
    poise_mat3 Rt = poise_mat3_transpose(cam->R);
    for (int c = 0; c < 4; c++) {
        poise_vec3 X = tracks_tag_corner(tag->size, c);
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
            m[n].local = poise_xform_apply(T->tags[t].pose, tracks_tag_corner(T->tags[t].size, c));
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
int tracks_solve_frame(tracks_fit *T, poise_ceres_corner *buf, int f, const poise_pose *prev1,
                       const poise_pose *prev2, int cold, poise_pose *pose, signed char *held,
                       int *iterations, poise_error *err) {
    int n = tracks_frame_corners(T, f, buf);
    poise_ceres_options o;
    poise_ceres_options_default(&o);
    o.max_iterations = cold ? 100 : T->opt->max_iterations;
    o.cold_start = cold;
    o.hold_neck_twist = T->hold_neck_twist;
    o.function_tolerance = cold ? 1e-7 : T->track_tolerance;
    poise_ceres_summary s;
    if (poise_ceres_fit_corners(&T->body, T->cams, buf, n, T->opt->huber_px, prev1, prev2,
                                tracks_smoothness_weight(T), &o, pose, held, &s, err))
        return poise_error_prefix(err, "frame %d", f);
    if (iterations) *iterations += s.iterations;
    return 0;
}

static double frame_rms(tracks_fit *T, poise_ceres_corner *buf, int f, const poise_pose *pose) {
    int n = tracks_frame_corners(T, f, buf);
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
_Static_assert(POISE_JOINT_COUNT <= 32, "tracks_seen_joints: one bit per joint in an unsigned");
unsigned tracks_seen_joints(const tracks_fit *T, int f) {
    unsigned seen = 0;
    for (long k = T->first[f]; k < T->first[f] + T->count[f]; k++)
        for (int a = T->tags[T->det_tag[T->order[k]]].joint; a >= 0; a = poise_joint_parent(a))
            seen |= 1u << a;
    return seen;
}

/* poses[f - 2] for frame f's smoothness prediction 2 x[f-1] - x[f-2], with
 * the joints nobody sees in f at poses[f - 1]'s angles: zero velocity. */
static poise_pose two_back_unseen_held(const tracks_fit *T, const poise_pose *poses, int f) {
    unsigned seen = tracks_seen_joints(T, f);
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
            if (tracks_solve_frame(T, buf, f, NULL, NULL, 1, &a, held, &it, err)) return -1;
            double best = frame_rms(T, buf, f, &a);
            for (int c = 0; c < 2; c++) {
                if (c == 0 ? last < 0 : !have_prior) continue;
                poise_pose b = c == 0 ? poses[last] : prior;
                signed char hb[POISE_DOF_COUNT] = {0};
                if (tracks_solve_frame(T, buf, f, NULL, NULL, 1, &b, hb, &it, err)) return -1;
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
            if (tracks_solve_frame(T, buf, f, smooth ? &poses[f - 1] : NULL, smooth ? &p2 : NULL, 0,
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
        if (tracks_solve_frame(T, T->corners, f, smooth ? &poses[f - 1] : NULL, smooth ? &p2 : NULL,
                               0, &x, held, &it, err))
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

int tracks_track_pass(tracks_fit *T, poise_pose *poses, const unsigned char *flagged,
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
    if (fit_parallel_for(2, tracks_worker_threads(T), track_half_task, h)) {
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
void tracks_bridge(tracks_fit *T, poise_pose *poses, const unsigned char *flagged) {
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
long tracks_bridge_unseen_joints(tracks_fit *T, poise_pose *poses, const unsigned char *flagged) {
    unsigned *mask = malloc(sizeof *mask * (size_t)T->nframes);
    int *prev = malloc(sizeof *prev * (size_t)T->nframes),
        *next = malloc(sizeof *next * (size_t)T->nframes);
    long bridged = 0;
    if (!mask || !prev || !next) {
        free(mask), free(prev), free(next);
        return -1;
    }
    /* Flagged frames are not solved (their poses are filled later by tracks_bridge()),
     * so they count as unseen here whatever they detected. */
    for (int f = 0; f < T->nframes; f++)
        mask[f] = flagged[f] ? 0u : tracks_seen_joints(T, f);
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
