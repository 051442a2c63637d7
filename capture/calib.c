/* Calibration pipeline (capture/poise/calib.h): view selection, bad-view
 * rejection, extrinsics initialisation and the joint refinement. */
#include "poise/calib.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_JOINT_FRAMES 400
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

int poise_calib_view_from_tracks(const poise_board *board, const poise_track_row *rows,
                                 size_t nrows, int frame, poise_calib_view *v, poise_error *err) {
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

typedef struct pose {
    poise_mat3 R;
    poise_vec3 t;
} pose;

static pose pose_identity(void) {
    pose p = {poise_mat3_identity(), {0, 0, 0}};
    return p;
}
/* a * b (apply b, then a) */
static pose pose_mul(pose a, pose b) {
    pose p = {poise_mat3_mul(a.R, b.R), poise_v3_add(poise_mat3_apply(a.R, b.t), a.t)};
    return p;
}
static pose pose_inv(pose a) {
    poise_mat3 Rt = poise_mat3_transpose(a.R);
    pose p = {Rt, poise_v3_scale(poise_mat3_apply(Rt, a.t), -1)};
    return p;
}
static double rot_angle(poise_mat3 a, poise_mat3 b) {
    return poise_quat_angle_between(poise_mat3_to_quat(a), poise_mat3_to_quat(b));
}
/* R <- exp([w]) R */
static poise_mat3 rot_update(poise_mat3 R, const double w[3]) {
    double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    if (th < 1e-300) return R;
    poise_quat q = poise_quat_axis_angle(poise_v3(w[0] / th, w[1] / th, w[2] / th), th);
    return poise_mat3_mul(poise_quat_to_mat3(q), R);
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

/* ---- dense Cholesky (A symmetric positive definite, n x n, row-major) ---- */

static int chol_solve(double *A, double *b, int n) {
    for (int j = 0; j < n; j++) {
        double d = A[j * n + j];
        for (int k = 0; k < j; k++)
            d -= A[j * n + k] * A[j * n + k];
        if (!(d > 0)) return -1;
        d = sqrt(d);
        A[j * n + j] = d;
        for (int i = j + 1; i < n; i++) {
            double s = A[i * n + j];
            for (int k = 0; k < j; k++)
                s -= A[i * n + k] * A[j * n + k];
            A[i * n + j] = s / d;
        }
    }
    for (int i = 0; i < n; i++) {
        double s = b[i];
        for (int k = 0; k < i; k++)
            s -= A[i * n + k] * b[k];
        b[i] = s / A[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (int k = i + 1; k < n; k++)
            s -= A[k * n + i] * b[k];
        b[i] = s / A[i * n + i];
    }
    return 0;
}

/* 6x6 inverse via Cholesky on columns of the identity. */
static int inv6(const double *A, double *inv) {
    for (int c = 0; c < 6; c++) {
        double M[36], e[6] = {0};
        memcpy(M, A, sizeof M);
        e[c] = 1;
        if (chol_solve(M, e, 6)) return -1;
        for (int r = 0; r < 6; r++)
            inv[r * 6 + c] = e[r];
    }
    return 0;
}

/* ---- joint refinement of camera and board poses ---- */

typedef struct joint_obs {
    int cam, frame_slot;
    const poise_calib_view *view;
} joint_obs;

typedef struct joint_problem {
    int ncams, nframes;
    const poise_camera *cams; /* intrinsics */
    pose *cam_pose;           /* ref (camera 0) -> camera c; [0] fixed */
    pose *board_pose;         /* board -> ref, per frame slot */
    joint_obs *obs;
    int nobs;
} joint_problem;

static void skew_neg(poise_vec3 v, double M[9]) {
    /* -[v]x, so that d(R q)/d(w) = -[R q]x for R <- exp(w) R */
    M[0] = 0, M[1] = v.z, M[2] = -v.y;
    M[3] = -v.z, M[4] = 0, M[5] = v.x;
    M[6] = v.y, M[7] = -v.x, M[8] = 0;
}

static double joint_cost(const joint_problem *p, const pose *cp, const pose *bp) {
    double cost = 0;
    for (int o = 0; o < p->nobs; o++) {
        const joint_obs *ob = &p->obs[o];
        pose T = pose_mul(cp[ob->cam], bp[ob->frame_slot]);
        for (int k = 0; k < ob->view->npoints; k++) {
            poise_vec3 pc = poise_v3_add(poise_mat3_apply(T.R, ob->view->object[k]), T.t);
            double px[2];
            if (poise_camera_project_cam(&p->cams[ob->cam], pc, px, NULL)) return INFINITY;
            double r = hypot(px[0] - ob->view->pixels[k][0], px[1] - ob->view->pixels[k][1]);
            cost += r <= HUBER_PX ? r * r : 2 * HUBER_PX * r - HUBER_PX * HUBER_PX;
        }
    }
    return cost;
}

/* Levenberg-Marquardt with the board poses eliminated (Schur complement). Returns
 * the number of iterations, -1 on out-of-memory. */
static int joint_refine(joint_problem *p) {
    const int nc = 6 * (p->ncams - 1), F = p->nframes;
    double *U = calloc((size_t)(nc ? nc * nc : 1), sizeof *U);
    double *gc = calloc((size_t)(nc ? nc : 1), sizeof *gc);
    double *V = calloc((size_t)F * 36, sizeof *V), *gf = calloc((size_t)F * 6, sizeof *gf);
    double *W = calloc((size_t)(p->ncams > 1 ? p->ncams - 1 : 1) * F * 36, sizeof *W);
    double *Vinv = calloc((size_t)F * 36, sizeof *Vinv);
    double *S = calloc((size_t)(nc ? nc * nc : 1), sizeof *S),
           *rhs = calloc((size_t)(nc ? nc : 1), sizeof *rhs);
    pose *cp = malloc((size_t)p->ncams * sizeof *cp), *bp = malloc((size_t)F * sizeof *bp);
    int it = -1;
    if (!U || !gc || !V || !gf || !W || !Vinv || !S || !rhs || !cp || !bp) goto done;
    double lambda = 1e-3, cost = joint_cost(p, p->cam_pose, p->board_pose);
    for (it = 0; it < 100; it++) {
        memset(U, 0, (size_t)nc * nc * sizeof *U);
        memset(gc, 0, (size_t)nc * sizeof *gc);
        memset(V, 0, (size_t)F * 36 * sizeof *V);
        memset(gf, 0, (size_t)F * 6 * sizeof *gf);
        memset(W, 0, (size_t)(p->ncams > 1 ? p->ncams - 1 : 1) * F * 36 * sizeof *W);
        for (int o = 0; o < p->nobs; o++) {
            const joint_obs *ob = &p->obs[o];
            const pose C = p->cam_pose[ob->cam], B = p->board_pose[ob->frame_slot];
            for (int k = 0; k < ob->view->npoints; k++) {
                poise_vec3 bx = poise_mat3_apply(B.R, ob->view->object[k]);
                poise_vec3 q = poise_v3_add(bx, B.t);
                poise_vec3 cq = poise_mat3_apply(C.R, q);
                poise_vec3 pc = poise_v3_add(cq, C.t);
                double px[2], Jp[6];
                if (poise_camera_project_cam(&p->cams[ob->cam], pc, px, Jp)) continue;
                double r[2] = {px[0] - ob->view->pixels[k][0], px[1] - ob->view->pixels[k][1]};
                double rn = hypot(r[0], r[1]), w = rn <= HUBER_PX ? 1 : HUBER_PX / rn;
                /* d pc / d (w_c, t_c) = [-[Cq]x, I]; d pc / d (phi_f, t_f) =
                 * [C.R (-[B X]x), C.R] */
                double Sc[9], Sb[9], Jc[2][6], Jb[2][6];
                skew_neg(cq, Sc);
                skew_neg(bx, Sb);
                for (int a = 0; a < 2; a++) {
                    for (int j = 0; j < 3; j++) {
                        double s1 = 0, s2 = 0, s3 = 0;
                        for (int m = 0; m < 3; m++) {
                            s1 += Jp[a * 3 + m] * Sc[m * 3 + j];
                            /* (C.R Sb)[m][j] */
                            double rs = 0;
                            for (int l = 0; l < 3; l++)
                                rs += C.R.m[m * 3 + l] * Sb[l * 3 + j];
                            s2 += Jp[a * 3 + m] * rs;
                            s3 += Jp[a * 3 + m] * C.R.m[m * 3 + j];
                        }
                        Jc[a][j] = s1, Jc[a][3 + j] = Jp[a * 3 + j];
                        Jb[a][j] = s2, Jb[a][3 + j] = s3;
                    }
                }
                double *Vf = &V[ob->frame_slot * 36], *gff = &gf[ob->frame_slot * 6];
                for (int i = 0; i < 6; i++) {
                    for (int j = 0; j < 6; j++)
                        Vf[i * 6 + j] += w * (Jb[0][i] * Jb[0][j] + Jb[1][i] * Jb[1][j]);
                    gff[i] -= w * (Jb[0][i] * r[0] + Jb[1][i] * r[1]);
                }
                if (ob->cam > 0) {
                    int c0 = 6 * (ob->cam - 1);
                    double *Wb = &W[((size_t)(ob->cam - 1) * F + ob->frame_slot) * 36];
                    for (int i = 0; i < 6; i++) {
                        for (int j = 0; j < 6; j++) {
                            U[(c0 + i) * nc + c0 + j] +=
                                w * (Jc[0][i] * Jc[0][j] + Jc[1][i] * Jc[1][j]);
                            Wb[i * 6 + j] += w * (Jc[0][i] * Jb[0][j] + Jc[1][i] * Jb[1][j]);
                        }
                        gc[c0 + i] -= w * (Jc[0][i] * r[0] + Jc[1][i] * r[1]);
                    }
                }
            }
        }
        int accepted = 0;
        for (int attempt = 0; attempt < 10 && !accepted; attempt++) {
            /* Damped blocks, Schur complement S = U - W V^-1 W^T. */
            int singular = 0;
            for (int f = 0; f < F && !singular; f++) {
                double Vd[36];
                memcpy(Vd, &V[f * 36], sizeof Vd);
                for (int i = 0; i < 6; i++)
                    Vd[i * 7] *= 1 + lambda, Vd[i * 7] += 1e-12;
                singular = inv6(Vd, &Vinv[f * 36]);
            }
            if (singular) {
                lambda *= 10;
                continue;
            }
            memcpy(S, U, (size_t)nc * nc * sizeof *S);
            memcpy(rhs, gc, (size_t)nc * sizeof *rhs);
            for (int i = 0; i < nc; i++)
                S[i * nc + i] *= 1 + lambda, S[i * nc + i] += 1e-12;
            for (int f = 0; f < F; f++) {
                const double *Vi = &Vinv[f * 36], *g = &gf[f * 6];
                for (int a = 0; a + 1 < p->ncams; a++) {
                    const double *Wa = &W[((size_t)a * F + f) * 36];
                    double WV[36]; /* Wa Vi */
                    for (int i = 0; i < 6; i++)
                        for (int j = 0; j < 6; j++) {
                            double s = 0;
                            for (int m = 0; m < 6; m++)
                                s += Wa[i * 6 + m] * Vi[m * 6 + j];
                            WV[i * 6 + j] = s;
                        }
                    for (int i = 0; i < 6; i++) {
                        double s = 0;
                        for (int m = 0; m < 6; m++)
                            s += WV[i * 6 + m] * g[m];
                        rhs[6 * a + i] -= s;
                    }
                    for (int b = 0; b + 1 < p->ncams; b++) {
                        const double *Wb = &W[((size_t)b * F + f) * 36];
                        for (int i = 0; i < 6; i++)
                            for (int j = 0; j < 6; j++) {
                                double s = 0;
                                for (int m = 0; m < 6; m++)
                                    s += WV[i * 6 + m] * Wb[j * 6 + m];
                                S[(6 * a + i) * nc + 6 * b + j] -= s;
                            }
                    }
                }
            }
            if (nc && chol_solve(S, rhs, nc)) {
                lambda *= 10;
                continue;
            }
            /* Back-substitute the board steps and try the update. */
            for (int c = 0; c < p->ncams; c++)
                cp[c] = p->cam_pose[c];
            for (int c = 1; c < p->ncams; c++) {
                cp[c].R = rot_update(cp[c].R, &rhs[6 * (c - 1)]);
                cp[c].t = poise_v3_add(cp[c].t, poise_v3(rhs[6 * (c - 1) + 3], rhs[6 * (c - 1) + 4],
                                                         rhs[6 * (c - 1) + 5]));
            }
            for (int f = 0; f < F; f++) {
                double g[6], d[6];
                memcpy(g, &gf[f * 6], sizeof g);
                for (int a = 0; a + 1 < p->ncams; a++) {
                    const double *Wa = &W[((size_t)a * F + f) * 36];
                    for (int j = 0; j < 6; j++)
                        for (int i = 0; i < 6; i++)
                            g[j] -= Wa[i * 6 + j] * rhs[6 * a + i];
                }
                for (int i = 0; i < 6; i++) {
                    d[i] = 0;
                    for (int j = 0; j < 6; j++)
                        d[i] += Vinv[f * 36 + i * 6 + j] * g[j];
                }
                bp[f].R = rot_update(p->board_pose[f].R, d);
                bp[f].t = poise_v3_add(p->board_pose[f].t, poise_v3(d[3], d[4], d[5]));
            }
            double nc2 = joint_cost(p, cp, bp);
            if (nc2 < cost) {
                double rel = (cost - nc2) / (cost > 0 ? cost : 1);
                memcpy(p->cam_pose, cp, (size_t)p->ncams * sizeof *cp);
                memcpy(p->board_pose, bp, (size_t)F * sizeof *bp);
                cost = nc2;
                lambda = fmax(lambda / 3, 1e-9);
                accepted = 1;
                if (rel < 1e-12) goto converged;
            } else {
                lambda *= 5;
            }
        }
        if (!accepted) break;
    }
converged:
done:
    free(U), free(gc), free(V), free(gf), free(W), free(Vinv), free(S), free(rhs), free(cp),
        free(bp);
    return it;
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
    joint_problem jp;
    memset(&jp, 0, sizeof jp);
    int *slot_frame = NULL, rc = 0;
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
        int coverage[64] = {0};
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
            if (r->used)
                for (int k = 0; k < in->views[i].npoints; k++) {
                    int gx = (int)(8 * (in->views[i].pixels[k][0] + 0.5) / in->width);
                    int gy = (int)(8 * (in->views[i].pixels[k][1] + 0.5) / in->height);
                    if (gx >= 0 && gx < 8 && gy >= 0 && gy < 8) coverage[gy * 8 + gx] = 1;
                }
        }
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
    }

    /* 3. Frames for the joint problem: seen by >= 2 cameras, plus the floor frame. */
    {
        int maxf = -1;
        for (int c = 0; c < ncams; c++)
            if (inputs[c].nviews) {
                int f = inputs[c].views[inputs[c].nviews - 1].frame;
                maxf = f > maxf ? f : maxf;
            }
        slot_frame = malloc((size_t)(maxf + 2) * sizeof *slot_frame);
        if (!slot_frame) {
            rc = poise_error_set(err, "out of memory");
            goto fail;
        }
        int nshared = 0;
        for (int f = 0; f <= maxf; f++) {
            if (!o->synchronized && f != o->floor_frame) continue;
            int seen = 0;
            for (int c = 0; c < ncams; c++) {
                int v = find_view(&inputs[c], f);
                seen += v >= 0 && cw[c].good[v];
            }
            if (seen >= 2) slot_frame[nshared++] = f;
        }
        rep->shared_frames = nshared;
        /* Keep at most MAX_JOINT_FRAMES, evenly spread. */
        int keep = nshared < MAX_JOINT_FRAMES ? nshared : MAX_JOINT_FRAMES;
        for (int i = 0; i < keep; i++)
            slot_frame[i] = slot_frame[(long)i * nshared / keep];
        jp.nframes = keep;
        if (o->floor_frame >= 0) {
            int have = 0;
            for (int i = 0; i < keep; i++)
                have |= slot_frame[i] == o->floor_frame;
            if (!have) slot_frame[jp.nframes++] = o->floor_frame;
        }
    }
    if (ncams > 1 && rep->shared_frames == 0) {
        rc = poise_error_set(err, "no frame shows the board to two cameras at once with a good "
                                  "view: extrinsics need the board seen by several cameras");
        goto fail;
    }

    /* Initial camera poses relative to camera 0: breadth-first over cameras, each
     * linked to an already placed one by the medoid of per-frame relative poses. */
    jp.ncams = ncams;
    jp.cams = rig->cameras;
    jp.cam_pose = malloc((size_t)ncams * sizeof *jp.cam_pose);
    jp.board_pose = malloc((size_t)(jp.nframes ? jp.nframes : 1) * sizeof *jp.board_pose);
    int *placed = calloc((size_t)ncams, sizeof *placed);
    pose *cand = malloc((size_t)(jp.nframes ? jp.nframes : 1) * sizeof *cand);
    if (!jp.cam_pose || !jp.board_pose || !placed || !cand) {
        free(placed), free(cand);
        rc = poise_error_set(err, "out of memory");
        goto fail;
    }
    jp.cam_pose[0] = pose_identity();
    placed[0] = 1;
    for (int progress = 1; progress;) {
        progress = 0;
        for (int c = 1; c < ncams; c++) {
            if (placed[c]) continue;
            for (int a = 0; a < ncams && !placed[c]; a++) {
                if (!placed[a]) continue;
                int n = 0;
                for (int s = 0; s < jp.nframes; s++) {
                    int va = find_view(&inputs[a], slot_frame[s]),
                        vc = find_view(&inputs[c], slot_frame[s]);
                    if (va < 0 || vc < 0 || !cw[a].good[va] || !cw[c].good[vc]) continue;
                    /* ref -> c = (board -> c) (board -> a)^-1 (ref -> a) */
                    cand[n++] =
                        pose_mul(pose_mul(cw[c].view_pose[vc], pose_inv(cw[a].view_pose[va])),
                                 jp.cam_pose[a]);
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
                jp.cam_pose[c] = cand[best];
                placed[c] = progress = 1;
            }
        }
    }
    for (int c = 1; c < ncams; c++)
        if (!placed[c]) {
            free(placed), free(cand);
            rc = poise_error_set(err,
                                 "camera %s never sees the board together with the others: "
                                 "its extrinsics cannot be found",
                                 rep->cameras[c].name);
            goto fail;
        }
    free(placed), free(cand);

    /* Board poses (in camera 0's frame) from the first camera that saw each frame,
     * and the observations. */
    jp.obs = malloc((size_t)(jp.nframes ? jp.nframes : 1) * ncams * sizeof *jp.obs);
    if (!jp.obs) {
        rc = poise_error_set(err, "out of memory");
        goto fail;
    }
    rep->floor_cameras = 0;
    for (int s = 0; s < jp.nframes; s++) {
        int init = 0;
        for (int c = 0; c < ncams; c++) {
            int v = find_view(&inputs[c], slot_frame[s]);
            if (v < 0 || !cw[c].good[v]) continue;
            if (!init) {
                jp.board_pose[s] = pose_mul(pose_inv(jp.cam_pose[c]), cw[c].view_pose[v]);
                init = 1;
            }
            jp.obs[jp.nobs].cam = c, jp.obs[jp.nobs].frame_slot = s;
            jp.obs[jp.nobs].view = &inputs[c].views[v];
            jp.nobs++;
            if (slot_frame[s] == o->floor_frame) rep->floor_cameras++;
        }
        if (!init && slot_frame[s] == o->floor_frame) {
            rc = poise_error_set(err,
                                 "floor frame %d: no camera has a good view of the board "
                                 "there",
                                 o->floor_frame);
            goto fail;
        }
    }
    if (jp.nframes > 0) rep->joint_iterations = joint_refine(&jp);
    if (rep->joint_iterations < 0) {
        rc = poise_error_set(err, "out of memory in the joint refinement");
        goto fail;
    }

    /* 4. World frame. ref = (board -> ref at the floor frame) * (world -> board). */
    pose world_to_ref = pose_identity();
    if (o->floor_frame >= 0) {
        int s = 0;
        while (slot_frame[s] != o->floor_frame)
            s++;
        /* world = F (board - origin), F = the floor rotation */
        pose w2b = {poise_mat3_transpose(poise_board_floor_rotation()), o->floor_origin};
        world_to_ref = pose_mul(jp.board_pose[s], w2b);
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
        pose T = pose_mul(jp.cam_pose[c], world_to_ref);
        rig->cameras[c].R = T.R, rig->cameras[c].t = T.t;
    }

    /* Final figures: every good view with the final model (board pose from the joint
     * solve when the frame was in it, else the view's own pose). */
    double all_s = 0;
    long all_n = 0;
    for (int c = 0; c < ncams; c++) {
        double s = 0;
        long n = 0;
        for (int i = 0; i < inputs[c].nviews; i++) {
            if (!cw[c].good[i]) continue;
            const poise_calib_view *v = &inputs[c].views[i];
            pose B = cw[c].view_pose[i];
            for (int k = 0; k < jp.nframes; k++)
                if (slot_frame[k] == v->frame) B = pose_mul(jp.cam_pose[c], jp.board_pose[k]);
            double r = view_rms(&rig->cameras[c], v, B);
            rep->cameras[c].per_view[i].rms_px = r;
            s += r * r * v->npoints, n += v->npoints;
        }
        rep->cameras[c].rms_px = n ? sqrt(s / n) : NAN;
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
    free(cw), free(slot_frame), free(jp.cam_pose), free(jp.board_pose), free(jp.obs);
    return rc;
}
