/* poise_fit_tracks' clip smoother: every frame's corners and the motion's
 * smoothness solved jointly in overlapping runs (poise_ceres_smooth_corners;
 * docs/fitting.md, step 5 and fit10-fit12). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit_util.h"
#include "tracks_fit.h"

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
    return tracks_smoothness_weight(T) * T->opt->fps * GAP_JERK_S;
}
static int gap_edge_frames(const tracks_fit *T) {
    return (int)lround(T->opt->fps * GAP_EDGE_S);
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
            n = tracks_append_frame_corners(T, f, f - a, c->corners, c->frame_of, n);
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
                                       c->hold, T->opt->huber_px, tracks_smoothness_weight(T),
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
int tracks_smooth_clip(tracks_fit *T, poise_pose *poses, const unsigned char *flagged,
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
        unsigned seen = tracks_seen_joints(T, f);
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
    if (fit_parallel_for(1 + halves, tracks_worker_threads(T), smooth_chain_task, c)) {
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
