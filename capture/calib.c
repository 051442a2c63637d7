/* Calibration pipeline (capture/poise/calib.h): view selection, bad-view
 * rejection, extrinsics initialisation and the joint refinement. */
#include "poise/calib.h"

#include "calib_bundle.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Bundle size caps (views beyond them are evenly thinned; the floor frame is always
 * kept): enough for sub-0.1 % focal lengths, small enough for a second or two. */
#define BUNDLE_MAX_VIEWS_PER_CAMERA 150
#define BUNDLE_MAX_SYNC_FRAMES 300
#define BUNDLE_MAX_ITERATIONS 100
#define HUBER_PX 2.0

void poise_calib_options_default(poise_calib_options *o) {
    memset(o, 0, sizeof *o);
    o->max_views = 50;
    o->min_points = 12;
    o->bad_view_px = 1.0;
    o->bad_view_factor = 3.0;
    o->floor_frame = -1;
    o->synchronized = 1;
}

void poise_calib_view_free(poise_calib_view *v) {
    free(v->object);
    free(v->pixels);
    memset(v, 0, sizeof *v);
}

void poise_calib_report_free(poise_calib_report *r) {
    if (r->cameras)
        for (int c = 0; c < r->ncameras; c++)
            free(r->cameras[c].per_view);
    free(r->cameras);
    memset(r, 0, sizeof *r);
}

static void warn(poise_calib_report *r, const char *fmt, ...) {
    if (r->nwarnings >= 8) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->warnings[r->nwarnings++], sizeof r->warnings[0], fmt, ap);
    va_end(ap);
}

static int near_border(const double (*corners)[2], int width, int height, double border) {
    for (int k = 0; k < 4; k++)
        if (!(corners[k][0] >= border && corners[k][0] <= width - 1 - border &&
              corners[k][1] >= border && corners[k][1] <= height - 1 - border))
            return 1;
    return 0;
}

int poise_calib_view_from_tracks(const poise_board *board, const poise_track_row *rows,
                                 size_t nrows, int frame, int width, int height, double border_px,
                                 poise_calib_view *v, poise_error *err) {
    memset(v, 0, sizeof *v);
    v->frame = frame;
    if (!nrows) return 0;
    v->object = malloc(4 * nrows * sizeof *v->object);
    v->pixels = malloc(4 * nrows * sizeof *v->pixels);
    if (!v->object || !v->pixels) {
        poise_calib_view_free(v);
        return poise_error_set(err, "out of memory");
    }
    for (size_t i = 0; i < nrows; i++) {
        poise_vec3 c[4];
        if (poise_board_tag_corners(board, rows[i].tag_id, c)) continue; /* not a board tag */
        if (width > 0 && near_border(rows[i].corners, width, height, border_px)) continue;
        for (int k = 0; k < 4; k++) {
            v->object[v->npoints] = c[k];
            v->pixels[v->npoints][0] = rows[i].corners[k][0];
            v->pixels[v->npoints][1] = rows[i].corners[k][1];
            v->npoints++;
        }
    }
    return 0;
}

/* ---- small rigid-pose helpers ---- */

typedef calib_pose pose;
#define pose_identity calib_pose_identity
#define pose_mul calib_pose_mul
#define pose_inv calib_pose_inv

static double rot_angle(poise_mat3 a, poise_mat3 b) {
    return poise_quat_angle_between(poise_mat3_to_quat(a), poise_mat3_to_quat(b));
}

static double view_rms(const poise_camera *cam, const poise_calib_view *v, pose board) {
    double s = 0;
    for (int k = 0; k < v->npoints; k++) {
        poise_vec3 pc = poise_v3_add(poise_mat3_apply(board.R, v->object[k]), board.t);
        double px[2];
        if (poise_camera_project_cam(cam, pc, px, NULL)) return INFINITY;
        double dx = px[0] - v->pixels[k][0], dy = px[1] - v->pixels[k][1];
        s += dx * dx + dy * dy;
    }
    return v->npoints ? sqrt(s / v->npoints) : NAN;
}

/* ---- the pipeline ---- */

static double median(double *v, int n) {
    if (n <= 0) return NAN;
    for (int i = 1; i < n; i++) /* insertion sort: n is small */
        for (int j = i; j > 0 && v[j] < v[j - 1]; j--) {
            double t = v[j];
            v[j] = v[j - 1], v[j - 1] = t;
        }
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Index of the view of camera c at frame f, or -1 (views are in ascending frame). */
static int find_view(const poise_calib_input *in, int f) {
    int lo = 0, hi = in->nviews - 1;
    while (lo <= hi) {
        int mid = (lo + hi) / 2;
        if (in->views[mid].frame == f) return mid;
        if (in->views[mid].frame < f)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

typedef struct cam_work {
    pose *view_pose; /* board -> camera per view */
    int *good;       /* view usable for extrinsics */
} cam_work;

static int calibrate_intrinsics(const poise_calib_input *in, const poise_calib_options *o,
                                poise_camera *cam, poise_calib_camera_report *cr,
                                poise_error *err) {
    int n = in->nviews, ncand = 0;
    int *cand = malloc((size_t)(n ? n : 1) * sizeof *cand), *sel = NULL;
    const poise_calib_view **vs = NULL;
    double *rms = NULL;
    int rc = 0;
    if (!cand) return poise_error_set(err, "out of memory");
    for (int i = 0; i < n; i++)
        if (in->views[i].npoints >= o->min_points)
            cand[ncand++] = i;
        else if (in->views[i].npoints > 0) {
            cr->per_view[i].bad = 1;
            snprintf(cr->per_view[i].reason, sizeof cr->per_view[i].reason,
                     "only %d points (need %d)", in->views[i].npoints, o->min_points);
        }
    int nsel = ncand < o->max_views ? ncand : o->max_views;
    sel = malloc((size_t)(nsel ? nsel : 1) * sizeof *sel);
    vs = malloc((size_t)(nsel ? nsel : 1) * sizeof *vs);
    rms = malloc((size_t)(nsel ? nsel : 1) * sizeof *rms);
    if (!sel || !vs || !rms) {
        rc = poise_error_set(err, "out of memory");
        goto done;
    }
    for (int i = 0; i < nsel; i++)
        sel[i] = cand[(long)i * ncand / nsel];
    for (int pass = 0; pass < 2; pass++) {
        int m = 0;
        for (int i = 0; i < nsel; i++)
            if (!cr->per_view[sel[i]].bad) vs[m++] = &in->views[sel[i]];
        if ((rc = poise_calib_intrinsics_cv(vs, m, o, cam, &cr->intrinsics_rms_px, rms, err)))
            goto done;
        cr->views_used = m;
        if (pass == 1) break;
        /* Flag views far worse than the typical one, then calibrate again. */
        double *tmp = malloc((size_t)m * sizeof *tmp);
        if (!tmp) {
            rc = poise_error_set(err, "out of memory");
            goto done;
        }
        memcpy(tmp, rms, (size_t)m * sizeof *tmp);
        double thr = fmax(o->bad_view_factor * median(tmp, m), o->bad_view_px);
        free(tmp);
        int flagged = 0, k = 0;
        for (int i = 0; i < nsel; i++) {
            if (cr->per_view[sel[i]].bad) continue;
            if (rms[k] > thr && m - flagged > 3) {
                poise_calib_view_report *vr = &cr->per_view[sel[i]];
                vr->bad = 1;
                snprintf(vr->reason, sizeof vr->reason,
                         "RMS %.2f px in the first intrinsics pass (threshold %.2f)", rms[k], thr);
                flagged++;
            }
            k++;
        }
        if (!flagged) break;
    }
    for (int i = 0; i < nsel; i++)
        if (!cr->per_view[sel[i]].bad) cr->per_view[sel[i]].used = 1;
done:
    free(cand), free(sel), free(vs), free(rms);
    return rc;
}

/* The bundle's slots: obs (sorted by slot) with, per obs, the index of its view in
 * the camera's input. */
typedef struct bundle_slots {
    calib_bundle_obs *obs;
    int *view_index;
    int nobs, nslots;
    int floor_slot; /* -1: none */
} bundle_slots;

static void slots_free(bundle_slots *b) {
    free(b->obs), free(b->view_index);
    memset(b, 0, sizeof *b);
}

static int cmp_int(const void *a, const void *b) {
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

/* Synchronised: one slot per frame with a good view in any camera (at most
 * BUNDLE_MAX_SYNC_FRAMES, evenly spread, plus the floor frame). Otherwise one slot per
 * good view (at most BUNDLE_MAX_VIEWS_PER_CAMERA per camera) and one shared slot for
 * the floor frame. Fills rep->shared_frames and rep->floor_cameras. */
static int build_slots(const poise_calib_input *in, int ncams, const cam_work *cw,
                       const poise_calib_options *o, bundle_slots *bs, poise_calib_report *rep,
                       poise_error *err) {
    long total = 0;
    for (int c = 0; c < ncams; c++)
        total += in[c].nviews;
    int *frames = malloc((size_t)(total ? total : 1) * sizeof *frames);
    bs->obs = malloc((size_t)(total ? total : 1) * sizeof *bs->obs);
    bs->view_index = malloc((size_t)(total ? total : 1) * sizeof *bs->view_index);
    bs->floor_slot = -1;
    if (!frames || !bs->obs || !bs->view_index) {
        free(frames);
        return poise_error_set(err, "out of memory");
    }
    /* distinct frames with a good view, and how many cameras share each */
    int nf = 0;
    for (int c = 0; c < ncams; c++)
        for (int i = 0; i < in[c].nviews; i++)
            if (cw[c].good[i]) frames[nf++] = in[c].views[i].frame;
    qsort(frames, (size_t)nf, sizeof *frames, cmp_int);
    int nd = 0;
    rep->shared_frames = 0;
    for (int i = 0; i < nf;) {
        int j = i;
        while (j < nf && frames[j] == frames[i])
            j++;
        if (j - i >= 2 && (o->synchronized || frames[i] == o->floor_frame)) rep->shared_frames++;
        if (frames[i] == o->floor_frame) rep->floor_cameras = j - i;
        frames[nd++] = frames[i];
        i = j;
    }
    if (o->synchronized) {
        int keep = nd < BUNDLE_MAX_SYNC_FRAMES ? nd : BUNDLE_MAX_SYNC_FRAMES;
        for (int s = 0; s < nd; s++) {
            int pick = (long)s * keep / nd != (long)(s + 1) * keep / nd;
            if (!pick && frames[s] != o->floor_frame) continue;
            int used = 0;
            for (int c = 0; c < ncams; c++) {
                int v = find_view(&in[c], frames[s]);
                if (v < 0 || !cw[c].good[v]) continue;
                bs->obs[bs->nobs] = (calib_bundle_obs){c, bs->nslots, &in[c].views[v]};
                bs->view_index[bs->nobs++] = v;
                used = 1;
            }
            if (frames[s] == o->floor_frame) bs->floor_slot = bs->nslots;
            bs->nslots += used;
        }
    } else {
        for (int c = 0; c < ncams; c++) {
            int ng = 0;
            for (int i = 0; i < in[c].nviews; i++)
                ng += cw[c].good[i] && in[c].views[i].frame != o->floor_frame;
            int keep = ng < BUNDLE_MAX_VIEWS_PER_CAMERA ? ng : BUNDLE_MAX_VIEWS_PER_CAMERA;
            for (int i = 0, k = 0; i < in[c].nviews; i++) {
                if (!cw[c].good[i] || in[c].views[i].frame == o->floor_frame) continue;
                int pick = (long)k * keep / ng != (long)(k + 1) * keep / ng;
                k++;
                if (!pick) continue;
                bs->obs[bs->nobs] = (calib_bundle_obs){c, bs->nslots++, &in[c].views[i]};
                bs->view_index[bs->nobs++] = i;
            }
        }
        for (int c = 0; c < ncams && o->floor_frame >= 0; c++) {
            int v = find_view(&in[c], o->floor_frame);
            if (v < 0 || !cw[c].good[v]) continue;
            if (bs->floor_slot < 0) bs->floor_slot = bs->nslots++;
            bs->obs[bs->nobs] = (calib_bundle_obs){c, bs->floor_slot, &in[c].views[v]};
            bs->view_index[bs->nobs++] = v;
        }
    }
    free(frames);
    return 0;
}

/* Camera poses relative to camera 0: breadth-first over cameras, each linked to an
 * already placed one by the medoid of the relative poses over the slots both saw. */
static int initial_camera_poses(const poise_calib_input *in, int ncams, const cam_work *cw,
                                const bundle_slots *bs, pose *cam_pose, poise_calib_report *rep,
                                poise_error *err) {
    int *placed = calloc((size_t)ncams, sizeof *placed);
    int *vis = malloc((size_t)(bs->nslots ? bs->nslots : 1) * ncams * sizeof *vis);
    pose *cand = malloc((size_t)(bs->nslots ? bs->nslots : 1) * sizeof *cand);
    int rc = 0;
    if (!placed || !vis || !cand) {
        rc = poise_error_set(err, "out of memory");
        goto done;
    }
    (void)in;
    for (int i = 0; i < bs->nslots * ncams; i++)
        vis[i] = -1;
    for (int i = 0; i < bs->nobs; i++)
        vis[bs->obs[i].slot * ncams + bs->obs[i].cam] = bs->view_index[i];
    cam_pose[0] = pose_identity();
    placed[0] = 1;
    for (int progress = 1; progress;) {
        progress = 0;
        for (int c = 1; c < ncams; c++) {
            for (int a = 0; a < ncams && !placed[c]; a++) {
                if (!placed[a]) continue;
                int n = 0;
                for (int s = 0; s < bs->nslots; s++) {
                    int va = vis[s * ncams + a], vc = vis[s * ncams + c];
                    if (va < 0 || vc < 0) continue;
                    /* ref -> c = (board -> c) (board -> a)^-1 (ref -> a) */
                    cand[n++] = pose_mul(
                        pose_mul(cw[c].view_pose[vc], pose_inv(cw[a].view_pose[va])), cam_pose[a]);
                }
                if (!n) continue;
                int best = 0;
                double best_s = INFINITY;
                for (int i = 0; i < n && n <= 200; i++) {
                    double s = 0;
                    for (int j = 0; j < n; j++)
                        s += rot_angle(cand[i].R, cand[j].R) + poise_v3_dist(cand[i].t, cand[j].t);
                    if (s < best_s) best_s = s, best = i;
                }
                cam_pose[c] = cand[best];
                placed[c] = progress = 1;
            }
        }
    }
    for (int c = 1; c < ncams && !rc; c++)
        if (!placed[c])
            rc = poise_error_set(err,
                                 "camera %s never sees the board together with the others: "
                                 "its extrinsics cannot be found",
                                 rep->cameras[c].name);
done:
    free(placed), free(vis), free(cand);
    return rc;
}

int poise_calib_rig(const poise_calib_input *inputs, int ncams,
                    const poise_camera *fixed_intrinsics, const poise_calib_options *o,
                    poise_rig *rig, poise_calib_report *rep, poise_error *err) {
    memset(rig, 0, sizeof *rig);
    memset(rep, 0, sizeof *rep);
    rep->floor_frame = o->floor_frame;
    if (ncams < 1) return poise_error_set(err, "calibration: no cameras");
    cam_work *cw = calloc((size_t)ncams, sizeof *cw);
    rep->cameras = calloc((size_t)ncams, sizeof *rep->cameras);
    rep->ncameras = ncams;
    bundle_slots bs;
    memset(&bs, 0, sizeof bs);
    pose *cam_pose = NULL, *slot_pose = NULL;
    unsigned *free_mask = NULL;
    int rc = 0;
    if (!cw || !rep->cameras || poise_rig_alloc(rig, ncams, err)) {
        rc = poise_error_set(err, "out of memory");
        goto fail;
    }

    /* 1-2. Intrinsics and per-view poses. */
    for (int c = 0; c < ncams; c++) {
        const poise_calib_input *in = &inputs[c];
        poise_camera *cam = &rig->cameras[c];
        poise_calib_camera_report *cr = &rep->cameras[c];
        snprintf(cr->name, sizeof cr->name, "%s", in->name ? in->name : "cam");
        snprintf(cam->name, sizeof cam->name, "%s", cr->name);
        cam->width = in->width, cam->height = in->height;
        cam->R = poise_mat3_identity();
        cr->views = in->nviews;
        cr->per_view = calloc((size_t)(in->nviews ? in->nviews : 1), sizeof *cr->per_view);
        cw[c].view_pose = calloc((size_t)(in->nviews ? in->nviews : 1), sizeof *cw[c].view_pose);
        cw[c].good = calloc((size_t)(in->nviews ? in->nviews : 1), sizeof *cw[c].good);
        if (!cr->per_view || !cw[c].view_pose || !cw[c].good) {
            rc = poise_error_set(err, "out of memory");
            goto fail;
        }
        for (int i = 0; i < in->nviews; i++) {
            cr->per_view[i].frame = in->views[i].frame;
            cr->per_view[i].npoints = in->views[i].npoints;
            cr->per_view[i].rms_px = NAN;
        }
        if (fixed_intrinsics) {
            const poise_camera *fi = &fixed_intrinsics[c];
            cam->fx = fi->fx, cam->fy = fi->fy, cam->cx = fi->cx, cam->cy = fi->cy;
            memcpy(cam->dist, fi->dist, sizeof cam->dist);
        } else if (calibrate_intrinsics(in, o, cam, cr, err)) {
            poise_error_prefix(err, "camera %s", cr->name);
            rc = -1;
            goto fail;
        }
        /* Poses of every view; the same bad-view rule on the final model. */
        double *vr = malloc((size_t)(in->nviews ? in->nviews : 1) * sizeof *vr);
        int m = 0;
        if (!vr) {
            rc = poise_error_set(err, "out of memory");
            goto fail;
        }
        for (int i = 0; i < in->nviews; i++) {
            const poise_calib_view *v = &in->views[i];
            if (v->npoints < 8) continue;
            poise_error e2;
            double r;
            if (poise_calib_solve_pnp(cam, v->object, (const double(*)[2])v->pixels, v->npoints,
                                      &cw[c].view_pose[i].R, &cw[c].view_pose[i].t, &r, &e2))
                continue;
            cr->per_view[i].rms_px = r;
            cw[c].good[i] = 1;
            vr[m++] = r;
        }
        double thr = fmax(o->bad_view_factor * median(vr, m), o->bad_view_px);
        free(vr);
        for (int i = 0; i < in->nviews; i++) {
            poise_calib_view_report *r = &cr->per_view[i];
            if (cw[c].good[i] && r->rms_px > thr) {
                cw[c].good[i] = 0;
                if (!r->bad) {
                    r->bad = 1;
                    snprintf(r->reason, sizeof r->reason, "RMS %.2f px (threshold %.2f)", r->rms_px,
                             thr);
                }
            }
            if (r->bad) cr->views_bad++;
        }
    }

    /* 3. The bundle: slots (board poses) and their observations. */
    if ((rc = build_slots(inputs, ncams, cw, o, &bs, rep, err))) goto fail;
    if (ncams > 1 && rep->shared_frames == 0) {
        rc = poise_error_set(err, "no frame shows the board to two cameras at once with a good "
                                  "view: extrinsics need the board seen by several cameras");
        goto fail;
    }
    cam_pose = malloc((size_t)ncams * sizeof *cam_pose);
    slot_pose = malloc((size_t)(bs.nslots ? bs.nslots : 1) * sizeof *slot_pose);
    free_mask = calloc((size_t)ncams, sizeof *free_mask);
    if (!cam_pose || !slot_pose || !free_mask) {
        rc = poise_error_set(err, "out of memory");
        goto fail;
    }
    if ((rc = initial_camera_poses(inputs, ncams, cw, &bs, cam_pose, rep, err))) goto fail;
    /* Board poses (in camera 0's frame) from the first camera that saw each slot. */
    for (int i = 0; i < bs.nobs; i++) {
        const calib_bundle_obs *ob = &bs.obs[i];
        if (i == 0 || bs.obs[i - 1].slot != ob->slot)
            slot_pose[ob->slot] =
                pose_mul(pose_inv(cam_pose[ob->cam]), cw[ob->cam].view_pose[bs.view_index[i]]);
    }
    for (int c = 0; c < ncams; c++) {
        unsigned m = 0;
        if (!fixed_intrinsics) {
            m = (1u << 9) - 1;
            if (o->fix_k3) m &= ~(1u << CALIB_K3);
            if (o->fix_tangential) m &= ~((1u << CALIB_P1) | (1u << CALIB_P2));
        }
        free_mask[c] = m;
    }
    {
        calib_bundle b = {
            ncams,     bs.nslots,     bs.nobs,  rig->cameras,         cam_pose, slot_pose, bs.obs,
            free_mask, o->fix_aspect, HUBER_PX, BUNDLE_MAX_ITERATIONS};
        rep->joint_iterations = bs.nslots ? calib_bundle_refine(&b) : 0;
    }
    if (rep->joint_iterations < 0) {
        rc = poise_error_set(err, "out of memory in the joint refinement");
        goto fail;
    }

    /* 4. World frame. ref = (board -> ref at the floor frame) * (world -> board). */
    pose world_to_ref = pose_identity();
    if (o->floor_frame >= 0) {
        if (bs.floor_slot < 0) {
            rc =
                poise_error_set(err, "floor frame %d: no camera has a good view of the board there",
                                o->floor_frame);
            goto fail;
        }
        /* world = F (board - origin), F = the floor rotation */
        pose w2b = {poise_mat3_transpose(poise_board_floor_rotation()), o->floor_origin};
        world_to_ref = pose_mul(slot_pose[bs.floor_slot], w2b);
        if (rep->floor_cameras < ncams)
            warn(rep,
                 "floor frame %d is seen by %d of %d cameras (the others are placed through "
                 "the joint solve)",
                 o->floor_frame, rep->floor_cameras, ncams);
    } else {
        warn(rep, "no floor frame: the world frame is camera %s's (Y down, not the floor)",
             rep->cameras[0].name);
    }
    for (int c = 0; c < ncams; c++) {
        pose T = pose_mul(cam_pose[c], world_to_ref);
        rig->cameras[c].R = T.R, rig->cameras[c].t = T.t;
    }

    /* Final figures: every good view with the final model (board pose from the bundle,
     * or a new PnP with the final intrinsics for views left out of it). */
    double all_s = 0;
    long all_n = 0;
    for (int c = 0; c < ncams; c++) {
        poise_calib_camera_report *cr = &rep->cameras[c];
        const poise_calib_input *in = &inputs[c];
        int *slot_of = calloc((size_t)(in->nviews ? in->nviews : 1), sizeof *slot_of);
        if (!slot_of) {
            rc = poise_error_set(err, "out of memory");
            goto fail;
        }
        for (int i = 0; i < in->nviews; i++)
            slot_of[i] = -1;
        for (int i = 0; i < bs.nobs; i++)
            if (bs.obs[i].cam == c) slot_of[bs.view_index[i]] = bs.obs[i].slot;
        double s = 0;
        long n = 0;
        int coverage[64] = {0};
        if (!fixed_intrinsics) cr->views_used = 0;
        for (int i = 0; i < in->nviews; i++) {
            if (!fixed_intrinsics) cr->per_view[i].used = slot_of[i] >= 0;
            cr->views_used += cr->per_view[i].used && !fixed_intrinsics;
            if (cr->per_view[i].used)
                for (int k = 0; k < in->views[i].npoints; k++) {
                    int gx = (int)(8 * (in->views[i].pixels[k][0] + 0.5) / in->width);
                    int gy = (int)(8 * (in->views[i].pixels[k][1] + 0.5) / in->height);
                    if (gx >= 0 && gx < 8 && gy >= 0 && gy < 8) coverage[gy * 8 + gx] = 1;
                }
            if (!cw[c].good[i]) continue;
            const poise_calib_view *v = &in->views[i];
            pose B = cw[c].view_pose[i];
            poise_error e2;
            if (slot_of[i] >= 0)
                B = pose_mul(cam_pose[c], slot_pose[slot_of[i]]);
            else if (poise_calib_solve_pnp(&rig->cameras[c], v->object,
                                           (const double(*)[2])v->pixels, v->npoints, &B.R, &B.t,
                                           NULL, &e2))
                continue;
            double r = view_rms(&rig->cameras[c], v, B);
            cr->per_view[i].rms_px = r;
            s += r * r * v->npoints, n += v->npoints;
        }
        free(slot_of);
        int cov = 0;
        for (int k = 0; k < 64; k++)
            cov += coverage[k];
        cr->coverage = cov / 64.0;
        if (!fixed_intrinsics && cr->coverage < 0.5)
            warn(rep,
                 "%s: board corners cover only %.0f%% of the image: move the board into the "
                 "image corners and edges, distortion there is extrapolated",
                 cr->name, 100 * cr->coverage);
        if (!fixed_intrinsics && cr->views_used < 10)
            warn(rep, "%s: only %d views for intrinsics: 15-40 varied, tilted views are better",
                 cr->name, cr->views_used);
        cr->rms_px = n ? sqrt(s / n) : NAN;
        all_s += s, all_n += n;
    }
    rep->rms_px = all_n ? sqrt(all_s / all_n) : NAN;
    for (int c = 0; c < ncams; c++)
        if (poise_camera_validate(&rig->cameras[c], err)) {
            poise_error_prefix(err, "calibrated camera %s is invalid", rep->cameras[c].name);
            rc = -1;
            goto fail;
        }
    goto cleanup;
fail:
    poise_rig_free(rig);
    poise_calib_report_free(rep);
cleanup:
    if (cw)
        for (int c = 0; c < ncams; c++)
            free(cw[c].view_pose), free(cw[c].good);
    free(cw), free(cam_pose), free(slot_pose), free(free_mask);
    slots_free(&bs);
    return rc;
}
