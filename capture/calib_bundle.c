/* Bundle adjustment for calibration (capture/calib_bundle.h). */
#include "calib_bundle.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NI 9        /* intrinsics per camera */
#define NC (NI + 6) /* parameters per camera */

calib_pose calib_pose_identity(void) {
    calib_pose p = {poise_mat3_identity(), {0, 0, 0}};
    return p;
}

calib_pose calib_pose_mul(calib_pose a, calib_pose b) {
    calib_pose p = {poise_mat3_mul(a.R, b.R), poise_v3_add(poise_mat3_apply(a.R, b.t), a.t)};
    return p;
}

calib_pose calib_pose_inv(calib_pose a) {
    poise_mat3 Rt = poise_mat3_transpose(a.R);
    calib_pose p = {Rt, poise_v3_scale(poise_mat3_apply(Rt, a.t), -1)};
    return p;
}

/* R <- exp([w]x) R */
static poise_mat3 rot_update(poise_mat3 R, const double w[3]) {
    double th = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    if (th < 1e-300) return R;
    poise_quat q = poise_quat_axis_angle(poise_v3(w[0] / th, w[1] / th, w[2] / th), th);
    return poise_mat3_mul(poise_quat_to_mat3(q), R);
}

static calib_pose pose_update(calib_pose p, const double d[6]) {
    p.R = rot_update(p.R, d);
    p.t = poise_v3_add(p.t, poise_v3(d[3], d[4], d[5]));
    return p;
}

static void intr_get(const poise_camera *c, double th[NI]) {
    th[0] = c->fx, th[1] = c->fy, th[2] = c->cx, th[3] = c->cy;
    th[4] = c->dist[0], th[5] = c->dist[1], th[6] = c->dist[2], th[7] = c->dist[3];
    th[8] = c->dist[4];
}

static void intr_set(poise_camera *c, const double th[NI]) {
    c->fx = th[0], c->fy = th[1], c->cx = th[2], c->cy = th[3];
    c->dist[0] = th[4], c->dist[1] = th[5], c->dist[2] = th[6], c->dist[3] = th[7];
    c->dist[4] = th[8];
}

/* Dense Cholesky solve, A (n x n, row-major, SPD) overwritten. */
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

static double huber(double r, double d) {
    return r <= d ? r * r : 2 * d * r - d * d;
}

static double bundle_cost(const calib_bundle *b, const poise_camera *cams, const calib_pose *cp,
                          const calib_pose *sp) {
    double cost = 0;
    for (int o = 0; o < b->nobs; o++) {
        const calib_bundle_obs *ob = &b->obs[o];
        calib_pose T = calib_pose_mul(cp[ob->cam], sp[ob->slot]);
        for (int k = 0; k < ob->view->npoints; k++) {
            poise_vec3 pc = poise_v3_add(poise_mat3_apply(T.R, ob->view->object[k]), T.t);
            double px[2];
            if (poise_camera_project_cam(&cams[ob->cam], pc, px, NULL)) return INFINITY;
            cost += huber(hypot(px[0] - ob->view->pixels[k][0], px[1] - ob->view->pixels[k][1]),
                          b->huber_px);
        }
    }
    return cost;
}

/* Jacobian of one point's pixel w.r.t. the camera's 15 parameters (Jc) and the slot's 6
 * (Jb); returns the residual in r. -1 when the point is behind the camera. */
static int point_jacobian(const calib_bundle *b, const calib_bundle_obs *ob, int k, double r[2],
                          double Jc[2][NC], double Jb[2][6]) {
    const poise_camera *cam = &b->cams[ob->cam];
    const calib_pose C = b->cam_pose[ob->cam], B = b->slot_pose[ob->slot];
    poise_vec3 bx = poise_mat3_apply(B.R, ob->view->object[k]);
    poise_vec3 cq = poise_mat3_apply(C.R, poise_v3_add(bx, B.t));
    poise_vec3 pc = poise_v3_add(cq, C.t);
    double px[2], Jp[6];
    if (poise_camera_project_cam(cam, pc, px, Jp)) return -1;
    r[0] = px[0] - ob->view->pixels[k][0], r[1] = px[1] - ob->view->pixels[k][1];
    /* intrinsics */
    double x = pc.x / pc.z, y = pc.y / pc.z, r2 = x * x + y * y;
    poise_vec2 xd = poise_camera_distort(cam, (poise_vec2){x, y}, NULL);
    double dxd[5] = {x * r2, x * r2 * r2, 2 * x * y, r2 + 2 * x * x, x * r2 * r2 * r2};
    double dyd[5] = {y * r2, y * r2 * r2, r2 + 2 * y * y, 2 * x * y, y * r2 * r2 * r2};
    memset(Jc, 0, sizeof(double) * 2 * NC);
    Jc[0][CALIB_FX] = xd.x, Jc[1][CALIB_FY] = xd.y;
    Jc[0][CALIB_CX] = 1, Jc[1][CALIB_CY] = 1;
    for (int i = 0; i < 5; i++)
        Jc[0][CALIB_K1 + i] = cam->fx * dxd[i], Jc[1][CALIB_K1 + i] = cam->fy * dyd[i];
    if (b->fix_aspect) { /* fy = a fx: d/dfx picks up a d/dfy */
        double a = cam->fy / cam->fx;
        Jc[1][CALIB_FX] = a * Jc[1][CALIB_FY];
        Jc[1][CALIB_FY] = 0;
    }
    unsigned m = b->free_mask[ob->cam];
    for (int i = 0; i < NI; i++)
        if (!(m & (1u << i))) Jc[0][i] = Jc[1][i] = 0;
    /* camera pose: d pc / d (w_c, t_c) = [-[cq]x, I] */
    double S[9] = {0, cq.z, -cq.y, -cq.z, 0, cq.x, cq.y, -cq.x, 0};
    /* board pose: d pc / d (w_b, t_b) = [C.R (-[bx]x), C.R] */
    double Sb[9] = {0, bx.z, -bx.y, -bx.z, 0, bx.x, bx.y, -bx.x, 0}, RS[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double s = 0;
            for (int l = 0; l < 3; l++)
                s += C.R.m[i * 3 + l] * Sb[l * 3 + j];
            RS[i * 3 + j] = s;
        }
    for (int a = 0; a < 2; a++)
        for (int j = 0; j < 3; j++) {
            double s1 = 0, s2 = 0, s3 = 0;
            for (int l = 0; l < 3; l++) {
                s1 += Jp[a * 3 + l] * S[l * 3 + j];
                s2 += Jp[a * 3 + l] * RS[l * 3 + j];
                s3 += Jp[a * 3 + l] * C.R.m[l * 3 + j];
            }
            if (ob->cam > 0) Jc[a][NI + j] = s1, Jc[a][NI + 3 + j] = Jp[a * 3 + j];
            Jb[a][j] = s2, Jb[a][3 + j] = s3;
        }
    return 0;
}

int calib_bundle_refine(calib_bundle *b) {
    const int P = NC * b->ncams, F = b->nslots;
    double *U = calloc((size_t)P * P, sizeof *U), *gc = calloc((size_t)P, sizeof *gc);
    double *V = calloc((size_t)F * 36, sizeof *V), *gf = calloc((size_t)F * 6, sizeof *gf);
    double *Vinv = calloc((size_t)F * 36, sizeof *Vinv);
    double *W = calloc((size_t)(b->nobs ? b->nobs : 1) * NC * 6, sizeof *W);
    double *S = calloc((size_t)P * P, sizeof *S), *rhs = calloc((size_t)P, sizeof *rhs);
    int *first = calloc((size_t)F + 1, sizeof *first);
    poise_camera *cams = malloc((size_t)b->ncams * sizeof *cams);
    calib_pose *cp = malloc((size_t)b->ncams * sizeof *cp), *sp = malloc((size_t)F * sizeof *sp);
    int it = -1;
    if (!U || !gc || !V || !gf || !Vinv || !W || !S || !rhs || !first || !cams || !cp || !sp)
        goto done;
    /* obs of slot s: first[s] .. first[s+1]-1 (obs sorted by slot) */
    for (int o = 0, s = 0; s <= F; s++) {
        while (o < b->nobs && b->obs[o].slot < s)
            o++;
        first[s] = o;
    }
    double lambda = 1e-4, cost = bundle_cost(b, b->cams, b->cam_pose, b->slot_pose);
    if (!isfinite(cost)) {
        it = 0;
        goto done;
    }
    for (it = 0; it < b->max_iterations; it++) {
        memset(U, 0, (size_t)P * P * sizeof *U);
        memset(gc, 0, (size_t)P * sizeof *gc);
        memset(V, 0, (size_t)F * 36 * sizeof *V);
        memset(gf, 0, (size_t)F * 6 * sizeof *gf);
        memset(W, 0, (size_t)b->nobs * NC * 6 * sizeof *W);
        for (int o = 0; o < b->nobs; o++) {
            const calib_bundle_obs *ob = &b->obs[o];
            double *Uc = &U[(size_t)NC * ob->cam * P + NC * ob->cam], *g = &gc[NC * ob->cam];
            double *Vs = &V[ob->slot * 36], *gs = &gf[ob->slot * 6], *Wo = &W[(size_t)o * NC * 6];
            for (int k = 0; k < ob->view->npoints; k++) {
                double r[2], Jc[2][NC], Jb[2][6];
                if (point_jacobian(b, ob, k, r, Jc, Jb)) continue;
                double rn = hypot(r[0], r[1]), w = rn <= b->huber_px ? 1 : b->huber_px / rn;
                for (int i = 0; i < NC; i++) {
                    double a0 = w * Jc[0][i], a1 = w * Jc[1][i];
                    if (a0 == 0 && a1 == 0) continue;
                    for (int j = 0; j < NC; j++)
                        Uc[i * P + j] += a0 * Jc[0][j] + a1 * Jc[1][j];
                    for (int j = 0; j < 6; j++)
                        Wo[i * 6 + j] += a0 * Jb[0][j] + a1 * Jb[1][j];
                    g[i] -= a0 * r[0] + a1 * r[1];
                }
                for (int i = 0; i < 6; i++) {
                    double a0 = w * Jb[0][i], a1 = w * Jb[1][i];
                    for (int j = 0; j < 6; j++)
                        Vs[i * 6 + j] += a0 * Jb[0][j] + a1 * Jb[1][j];
                    gs[i] -= a0 * r[0] + a1 * r[1];
                }
            }
        }
        int accepted = 0;
        for (int attempt = 0; attempt < 10 && !accepted; attempt++) {
            int singular = 0;
            for (int s = 0; s < F && !singular; s++) {
                double Vd[36];
                memcpy(Vd, &V[s * 36], sizeof Vd);
                for (int i = 0; i < 6; i++)
                    Vd[i * 7] = Vd[i * 7] * (1 + lambda) + 1e-12;
                singular = inv6(Vd, &Vinv[s * 36]);
            }
            if (singular) {
                lambda *= 10;
                continue;
            }
            memcpy(S, U, (size_t)P * P * sizeof *S);
            memcpy(rhs, gc, (size_t)P * sizeof *rhs);
            for (int i = 0; i < P; i++)
                S[i * P + i] = S[i * P + i] == 0 ? 1 : S[i * P + i] * (1 + lambda) + 1e-12;
            for (int s = 0; s < F; s++) {
                const double *Vi = &Vinv[s * 36], *g = &gf[s * 6];
                for (int oa = first[s]; oa < first[s + 1]; oa++) {
                    const double *Wa = &W[(size_t)oa * NC * 6];
                    const int ca = NC * b->obs[oa].cam;
                    double WV[NC * 6]; /* Wa Vi */
                    for (int i = 0; i < NC; i++)
                        for (int j = 0; j < 6; j++) {
                            double t = 0;
                            for (int m = 0; m < 6; m++)
                                t += Wa[i * 6 + m] * Vi[m * 6 + j];
                            WV[i * 6 + j] = t;
                        }
                    for (int i = 0; i < NC; i++) {
                        double t = 0;
                        for (int m = 0; m < 6; m++)
                            t += WV[i * 6 + m] * g[m];
                        rhs[ca + i] -= t;
                    }
                    for (int ob2 = first[s]; ob2 < first[s + 1]; ob2++) {
                        const double *Wb = &W[(size_t)ob2 * NC * 6];
                        const int cb = NC * b->obs[ob2].cam;
                        for (int i = 0; i < NC; i++)
                            for (int j = 0; j < NC; j++) {
                                double t = 0;
                                for (int m = 0; m < 6; m++)
                                    t += WV[i * 6 + m] * Wb[j * 6 + m];
                                S[(size_t)(ca + i) * P + cb + j] -= t;
                            }
                    }
                }
            }
            if (chol_solve(S, rhs, P)) {
                lambda *= 10;
                continue;
            }
            for (int c = 0; c < b->ncams; c++) {
                const double *d = &rhs[NC * c];
                double th[NI];
                cams[c] = b->cams[c];
                intr_get(&cams[c], th);
                double aspect = th[1] / th[0];
                for (int i = 0; i < NI; i++)
                    th[i] += d[i];
                if (b->fix_aspect) th[1] = aspect * th[0];
                intr_set(&cams[c], th);
                cp[c] = c ? pose_update(b->cam_pose[c], d + NI) : b->cam_pose[c];
            }
            for (int s = 0; s < F; s++) {
                double g[6], d[6];
                memcpy(g, &gf[s * 6], sizeof g);
                for (int oa = first[s]; oa < first[s + 1]; oa++) {
                    const double *Wa = &W[(size_t)oa * NC * 6];
                    const double *dc = &rhs[NC * b->obs[oa].cam];
                    for (int j = 0; j < 6; j++)
                        for (int i = 0; i < NC; i++)
                            g[j] -= Wa[i * 6 + j] * dc[i];
                }
                for (int i = 0; i < 6; i++) {
                    d[i] = 0;
                    for (int j = 0; j < 6; j++)
                        d[i] += Vinv[s * 36 + i * 6 + j] * g[j];
                }
                sp[s] = pose_update(b->slot_pose[s], d);
            }
            double c2 = bundle_cost(b, cams, cp, sp);
            if (c2 < cost) {
                double rel = (cost - c2) / (cost > 0 ? cost : 1);
                memcpy(b->cams, cams, (size_t)b->ncams * sizeof *cams);
                memcpy(b->cam_pose, cp, (size_t)b->ncams * sizeof *cp);
                memcpy(b->slot_pose, sp, (size_t)F * sizeof *sp);
                cost = c2;
                lambda = fmax(lambda / 3, 1e-12);
                accepted = 1;
                if (rel < 1e-10) {
                    it++;
                    goto done;
                }
            } else {
                lambda *= 5;
            }
        }
        if (!accepted) break;
    }
done:
    free(U), free(gc), free(V), free(gf), free(Vinv), free(W), free(S), free(rhs), free(first);
    free(cams), free(cp), free(sp);
    return it;
}
