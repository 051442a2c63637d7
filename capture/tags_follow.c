/* Following a known tag between detections (capture/poise/tags.h,
 * poise_tag_follow): the tag's own pattern is aligned to the image by a
 * translation search and Gauss-Newton on the four corners, then verified cell by
 * cell. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "poise/homography.h"
#include "poise/tags.h"

/* Homography mapping tag coordinates (-1,1),(1,1),(1,-1),(-1,-1) (AprilTag corner
 * order, the black square's corners) to c[0..3]. h[8] = 1. Returns -1 when the
 * corners are degenerate. */
static int homography(const double c[4][2], double h[9]) {
    static const double tq[4][2] = {{-1, 1}, {1, 1}, {1, -1}, {-1, -1}};
    return poise_homography_4pt(tq, c, h);
}

static void project(const double h[9], double x, double y, double *u, double *v) {
    double w = h[6] * x + h[7] * y + h[8];
    *u = (h[0] * x + h[1] * y + h[2]) / w;
    *v = (h[3] * x + h[4] * y + h[5]) / w;
}

/* A grey patch (floats) copied from the frame, optionally blurred. */
typedef struct patch {
    float *px;
    int x0, y0, w, h;
} patch;

/* Bilinear sample at frame coordinates (pixel centres); -1 outside. */
static inline float sample(const patch *p, double x, double y) {
    x -= p->x0, y -= p->y0;
    if (!(x >= 0 && y >= 0 && x <= p->w - 1.001 && y <= p->h - 1.001)) return -1;
    int ix = (int)x, iy = (int)y;
    float fx = (float)(x - ix), fy = (float)(y - iy);
    const float *r = p->px + (size_t)iy * p->w + ix;
    float a = r[0] + fx * (r[1] - r[0]), b = r[p->w] + fx * (r[p->w + 1] - r[p->w]);
    return a + fy * (b - a);
}

static void blur_patch(patch *p, float *tmp, double sigma) {
    if (sigma <= 0) return;
    int r = (int)ceil(2.5 * sigma);
    if (r > 15) r = 15;
    float k[31];
    double s = 0;
    for (int i = -r; i <= r; i++)
        s += k[i + r] = (float)exp(-0.5 * i * i / (sigma * sigma));
    for (int i = 0; i <= 2 * r; i++)
        k[i] = (float)(k[i] / s);
    for (int pass = 0; pass < 2; pass++) {
        int dx = pass == 0, n = pass == 0 ? p->w : p->h;
        for (int y = 0; y < p->h; y++)
            for (int x = 0; x < p->w; x++) {
                float acc = 0;
                int at = dx ? x : y;
                for (int i = -r; i <= r; i++) {
                    int j = at + i;
                    j = j < 0 ? 0 : j >= n ? n - 1 : j;
                    acc +=
                        k[i + r] * (dx ? p->px[(size_t)y * p->w + j] : p->px[(size_t)j * p->w + x]);
                }
                tmp[(size_t)y * p->w + x] = acc;
            }
        memcpy(p->px, tmp, (size_t)p->w * p->h * sizeof *tmp);
    }
}

/* Template value at tag coordinates (x, y): the bitmap's cells (covering
 * [-L, L]^2) convolved with a Gaussian of sigma s (tag units), exactly (erf). */
typedef struct tmpl {
    const poise_image *bits;
    double L, cell;
} tmpl;

static void cell_weights(const tmpl *t, double x, double s, double *w) {
    int n = t->bits->width;
    double k = 1.0 / (sqrt(2.0) * s);
    for (int i = 0; i < n; i++) {
        double a = -t->L + i * t->cell, b = a + t->cell;
        w[i] = 0.5 * (erf((b - x) * k) - erf((a - x) * k));
    }
}

static double tmpl_value(const tmpl *t, const double *wx, const double *wy) {
    int n = t->bits->width;
    double v = 0, inside = 0;
    for (int j = 0; j < n; j++) {
        if (wy[j] < 1e-6) continue;
        const uint8_t *row = t->bits->data + (size_t)j * t->bits->stride;
        double s = 0, in = 0;
        for (int i = 0; i < n; i++)
            s += wx[i] * row[i] / 255.0, in += wx[i];
        v += wy[j] * s, inside += wy[j] * in;
    }
    /* Outside the bitmap the tag's surroundings are unknown: weight the bitmap
     * part only (renormalised). */
    return inside > 1e-6 ? v / inside : 1.0;
}

#define MAX_GRID 24 /* samples across the template, at most */

typedef struct samples {
    int n;
    double q[MAX_GRID * MAX_GRID][2]; /* tag coordinates */
    double t[MAX_GRID * MAX_GRID];    /* template values, 0 (black) .. 1 (white) */
} samples;

/* Grid over the template's extent [-ext, ext]^2 with the template's values at
 * blur s (tag units); the weights are separable, so one row and one column of
 * cell weights serve the whole grid. */
static void make_samples(const tmpl *t, int m, double ext, double s, samples *S) {
    double wx[MAX_GRID][16], wy[16]; /* bitmaps are at most 16 cells wide (checked) */
    for (int i = 0; i < m; i++)
        cell_weights(t, -ext + (i + 0.5) * 2 * ext / m, s, wx[i]);
    S->n = 0;
    for (int j = 0; j < m; j++) {
        double y = -ext + (j + 0.5) * 2 * ext / m;
        cell_weights(t, y, s, wy);
        for (int i = 0; i < m; i++) {
            S->q[S->n][0] = -ext + (i + 0.5) * 2 * ext / m, S->q[S->n][1] = y;
            S->t[S->n] = tmpl_value(t, wx[i], wy);
            S->n++;
        }
    }
}

/* Normalised cross-correlation of the template samples with the patch at the
 * corners c shifted by (dx, dy). */
static double ncc(const patch *p, const samples *S, const double h[9], double dx, double dy) {
    double st = 0, si = 0, stt = 0, sii = 0, sti = 0;
    int n = 0, every = S->n > 400 ? S->n / 400 : 1; /* a few hundred samples suffice */
    for (int j = 0; j < S->n; j += every) {
        double u, v;
        project(h, S->q[j][0], S->q[j][1], &u, &v);
        float I = sample(p, u + dx, v + dy);
        if (I < 0) continue;
        double t = S->t[j];
        st += t, si += I, stt += t * t, sii += (double)I * I, sti += t * I, n++;
    }
    if (n < S->n / every / 2) return -1;
    double ct = stt - st * st / n, ci = sii - si * si / n, cti = sti - st * si / n;
    return ct > 0 && ci > 0 ? cti / sqrt(ct * ci) : -1;
}

/* Solves the n x n system A x = b (n <= 10) in place; -1 if singular. */
static int solve(double A[10][10], double *b, int n) {
    for (int i = 0; i < n; i++) {
        int p = i;
        for (int r = i + 1; r < n; r++)
            if (fabs(A[r][i]) > fabs(A[p][i])) p = r;
        if (fabs(A[p][i]) < 1e-12) return -1;
        for (int k = 0; k < n; k++) {
            double t = A[i][k];
            A[i][k] = A[p][k], A[p][k] = t;
        }
        double t = b[i];
        b[i] = b[p], b[p] = t;
        for (int r = i + 1; r < n; r++) {
            double f = A[r][i] / A[i][i];
            for (int k = i; k < n; k++)
                A[r][k] -= f * A[i][k];
            b[r] -= f * b[i];
        }
    }
    for (int i = n - 1; i >= 0; i--) {
        for (int k = i + 1; k < n; k++)
            b[i] -= A[i][k] * b[k];
        b[i] /= A[i][i];
    }
    return 0;
}

/* Gauss-Newton on the 8 corner coordinates and the photometric gain/offset
 * (image = gain * template + offset), Huber-weighted. */
static int align(const patch *p, const samples *S, double c[4][2], double *gain, double *offset,
                 int iters) {
    double a = *gain, b = *offset;
    for (int it = 0; it < iters; it++) {
        double h[9], hk[8][9];
        if (homography(c, h)) return -1;
        const double eps = 1e-3;
        for (int k = 0; k < 8; k++) {
            double ck[4][2];
            memcpy(ck, c, sizeof ck);
            ck[k / 2][k % 2] += eps;
            if (homography(ck, hk[k])) return -1;
        }
        double A[10][10] = {{0}}, g[10] = {0};
        int used = 0;
        for (int j = 0; j < S->n; j++) {
            double u, v;
            project(h, S->q[j][0], S->q[j][1], &u, &v);
            float I = sample(p, u, v), Ix1 = sample(p, u + 0.5, v), Ix0 = sample(p, u - 0.5, v),
                  Iy1 = sample(p, u, v + 0.5), Iy0 = sample(p, u, v - 0.5);
            if (I < 0 || Ix1 < 0 || Ix0 < 0 || Iy1 < 0 || Iy0 < 0) continue;
            double gx = Ix1 - Ix0, gy = Iy1 - Iy0;
            double r = I - (a * S->t[j] + b);
            double w = fabs(r) < 20 ? 1 : 20 / fabs(r);
            double J[10];
            for (int k = 0; k < 8; k++) {
                double uk, vk;
                project(hk[k], S->q[j][0], S->q[j][1], &uk, &vk);
                J[k] = gx * (uk - u) / eps + gy * (vk - v) / eps;
            }
            J[8] = -S->t[j], J[9] = -1;
            for (int r1 = 0; r1 < 10; r1++) {
                g[r1] -= w * J[r1] * r;
                for (int r2 = r1; r2 < 10; r2++)
                    A[r1][r2] += w * J[r1] * J[r2];
            }
            used++;
        }
        if (used < S->n / 2) return -1;
        for (int r1 = 0; r1 < 10; r1++) {
            for (int r2 = 0; r2 < r1; r2++)
                A[r1][r2] = A[r2][r1];
            A[r1][r1] *= 1.0 + 1e-3; /* a little damping */
            A[r1][r1] += 1e-6;
        }
        if (solve(A, g, 10)) return -1;
        double step = 0;
        for (int k = 0; k < 8; k++) {
            double d = g[k];
            if (d > 2) d = 2;
            if (d < -2) d = -2;
            c[k / 2][k % 2] += d;
            step = fmax(step, fabs(d));
        }
        a += g[8], b += g[9];
        if (step < 0.005) break;
    }
    *gain = a, *offset = b;
    return 0;
}

void poise_tag_follow_options_default(poise_tag_follow_options *o) {
    o->max_mismatches = 4;
    o->min_contrast = 20;
    o->search_px = 0; /* automatic */
    o->psf_px = 0.8;
    o->grey_band = 0.15;
}

int poise_tag_follow(const poise_image *img, const poise_image *bits, int black_cells,
                     const double guess[4][2], const poise_tag_follow_options *o,
                     poise_tag_detection *out) {
    /* Size and extent of the guess; the search patch around it. */
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY}, side = 0;
    for (int k = 0; k < 4; k++) {
        for (int a = 0; a < 2; a++)
            lo[a] = fmin(lo[a], guess[k][a]), hi[a] = fmax(hi[a], guess[k][a]);
        side +=
            0.25 * hypot(guess[k][0] - guess[(k + 1) % 4][0], guess[k][1] - guess[(k + 1) % 4][1]);
    }
    if (!(side >= 4 && side <= 400) || bits->width > 16 || bits->height != bits->width ||
        black_cells < 1)
        return 0;
    const tmpl T = {bits, (double)bits->width / black_cells, 2.0 / black_cells};
    double search = o->search_px > 0 ? o->search_px : fmax(3, fmin(0.4 * side, 16));
    int pad = (int)ceil(search + 0.5 * (T.L - 1) * side + 6); /* the white ring, blur */
    patch P = {NULL, (int)floor(lo[0]) - pad, (int)floor(lo[1]) - pad, 0, 0};
    int x1 = (int)ceil(hi[0]) + pad, y1 = (int)ceil(hi[1]) + pad;
    if (P.x0 < 0 || P.y0 < 0 || x1 >= img->width || y1 >= img->height) return 0;
    P.w = x1 - P.x0 + 1, P.h = y1 - P.y0 + 1;
    size_t np = (size_t)P.w * P.h;
    float *buf = malloc(3 * np * sizeof *buf);
    samples *S = malloc(sizeof *S);
    if (!buf || !S) {
        free(buf), free(S);
        return -1;
    }
    float *orig = buf + np, *tmp = buf + 2 * np;
    for (int y = 0; y < P.h; y++)
        for (int x = 0; x < P.w; x++)
            orig[(size_t)y * P.w + x] = img->data[(size_t)(P.y0 + y) * img->stride + P.x0 + x];
    int m = (int)ceil(2.5 * side * T.L / 2.0); /* ~1.5 samples a pixel across */
    m = m < 16 ? 16 : m > MAX_GRID ? MAX_GRID : m;
    /* The translation search steps by up to a fifth of its radius; the coarse blur
     * is as wide as a step, so that the alignment converges from the best one. */
    int step = (int)ceil(search / 5);
    double c[4][2], h[9];
    memcpy(c, guess, sizeof c);
    int accepted = 0;
    double gain = 200, offset = 30; /* linear: the first Gauss-Newton step fits them */
    /* Coarse: both blurred (wide basin), translation search, then alignment; fine:
     * the frame as it is, two rounds of iterations. Template blur in tag units =
     * pixels * 2 / side. */
    const double coarse = fmax(1.0, fmax(0.7 * step, fmin(0.08 * side, 3.0)));
    /* A guess already within a pixel (refining a detection) needs no coarse level. */
    for (int level = search <= 1 ? 1 : 0; level < 3; level++) {
        double sb = level == 0 ? coarse : 0;
        if (level == 0) {
            memcpy(buf, orig, np * sizeof *buf);
            P.px = buf;
            blur_patch(&P, tmp, sb);
        } else {
            P.px = orig;
        }
        double s_px = sqrt(o->psf_px * o->psf_px + sb * sb);
        if (level < 2) make_samples(&T, m, T.L, s_px * 2.0 / side, S); /* level 2: as 1 */
        if (level == 0) {
            if (homography(c, h)) goto done;
            double best = -2, bx = 0, by = 0;
            int R = (int)ceil(search / step) * step;
            for (int dy = -R; dy <= R; dy += step)
                for (int dx = -R; dx <= R; dx += step) {
                    if (dx * dx + dy * dy > R * R) continue;
                    double sc = ncc(&P, S, h, dx, dy);
                    if (sc > best) best = sc, bx = dx, by = dy;
                }
            if (best < 0.5) goto done; /* nothing like the tag here */
            for (int k = 0; k < 4; k++)
                c[k][0] += bx, c[k][1] += by;
        }
        if (align(&P, S, c, &gain, &offset, level == 0 ? 8 : 6)) goto done;
    }
    /* Verification on the unblurred frame: every cell's mean (3x3 samples over its
     * central half) against the midpoint of the fitted black and white levels, on
     * the side the blurred template puts the cell (on a tag 1.5 px a cell, a white
     * cell among black ones is seen darker than the midpoint, and so it should). */
    if (!(gain >= o->min_contrast)) goto done;
    if (homography(c, h)) goto done;
    P.px = orig;
    int n = bits->width, mismatches = 0;
    double thr = offset + 0.5 * gain, msum = 0, s_t = o->psf_px * 2.0 / side;
    int counted = 0;
    /* The 3x3 samples of every cell lie on 3n columns and 3n rows of tag
     * coordinates: their template weights are computed once per column and row. */
    double w3[48][16];
    for (int i = 0; i < 3 * n; i++)
        cell_weights(&T, -T.L + (i / 3 + 0.5 + 0.25 * (i % 3 - 1)) * T.cell, s_t, w3[i]);
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            double sI = 0, sM = 0;
            int ns = 0;
            for (int sy = 0; sy < 3; sy++)
                for (int sx = 0; sx < 3; sx++) {
                    double x = -T.L + (i + 0.5 + 0.25 * (sx - 1)) * T.cell,
                           y = -T.L + (j + 0.5 + 0.25 * (sy - 1)) * T.cell, u, v;
                    project(h, x, y, &u, &v);
                    float I = sample(&P, u, v);
                    if (I >= 0) sI += I, sM += tmpl_value(&T, w3[3 * i + sx], w3[3 * j + sy]), ns++;
                }
            if (!ns) goto done;
            sI /= ns, sM /= ns;
            if (fabs(sM - 0.5) < o->grey_band) continue; /* blurred to grey: no evidence */
            int white = sM >= 0.5;
            double d = white ? sI - thr : thr - sI;
            mismatches += d < 0;
            msum += d;
            counted++;
        }
    /* Shape sanity: the fit must stay near the guess's size; most cells must count. */
    double side2 = 0;
    for (int k = 0; k < 4; k++)
        side2 += 0.25 * hypot(c[k][0] - c[(k + 1) % 4][0], c[k][1] - c[(k + 1) % 4][1]);
    if (mismatches > o->max_mismatches || counted < n * n / 2 || side2 < 0.75 * side ||
        side2 > 1.33 * side)
        goto done;
    memset(out, 0, sizeof *out);
    memcpy(out->corners, c, sizeof c);
    project(h, 0, 0, &out->centre[0], &out->centre[1]);
    out->hamming = mismatches;
    out->margin = msum / counted;
    accepted = 1;
done:
    free(buf), free(S);
    return accepted;
}
