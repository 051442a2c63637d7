/* A calibrated camera against a known one (capture/poise/calib.h). */
#include <math.h>
#include <string.h>

#include "poise/calib.h"

#define GRID 9

static double det3(const double M[9]) {
    return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) +
           M[2] * (M[3] * M[7] - M[4] * M[6]);
}

static poise_vec2 grid_pixel(const poise_camera *c, int k) {
    return (poise_vec2){(k % GRID) * (c->width - 1.0) / (GRID - 1),
                        (k / GRID) * (c->height - 1.0) / (GRID - 1)};
}

int poise_calib_compare(const poise_camera *g, const poise_camera *e, poise_calib_comparison *out,
                        poise_error *err) {
    memset(out, 0, sizeof *out);
    if (g->width != e->width || g->height != e->height)
        return poise_error_set(err, "camera %s: image %dx%d, reference %dx%d", e->name, e->width,
                               e->height, g->width, g->height);
    out->fx_rel = e->fx / g->fx - 1, out->fy_rel = e->fy / g->fy - 1;
    out->principal_px = hypot(e->cx - g->cx, e->cy - g->cy);
    out->centre_m = poise_v3_dist(poise_camera_centre(e), poise_camera_centre(g));
    out->rotation_deg =
        poise_quat_angle_between(poise_mat3_to_quat(e->R), poise_mat3_to_quat(g->R)) / POISE_DEG;

    /* Rays of the grid pixels under both models (camera frames). */
    enum { N = GRID * GRID };
    poise_vec3 rg[N], re[N];
    for (int k = 0; k < N; k++) {
        poise_vec2 pix = grid_pixel(g, k), xg, xe;
        if (poise_camera_undistort(g, poise_camera_pixel_to_distorted(g, pix), &xg) ||
            poise_camera_undistort(e, poise_camera_pixel_to_distorted(e, pix), &xe))
            return poise_error_set(err, "camera %s: pixel (%.0f, %.0f) does not undistort", e->name,
                                   pix.x, pix.y);
        rg[k] = poise_v3_normalize(poise_v3(xg.x, xg.y, 1));
        re[k] = poise_v3_normalize(poise_v3(xe.x, xe.y, 1));
    }
    /* Small rotation w minimising sum |rg + w x rg - re|^2:
     * (sum [rg]x^T [rg]x) w = sum rg x (re - rg), solved by Cramer's rule. */
    double A[9] = {0}, b[3] = {0}, w[3];
    for (int k = 0; k < N; k++) {
        poise_vec3 r = rg[k], c = poise_v3_cross(r, poise_v3_sub(re[k], rg[k]));
        double rr = poise_v3_dot(r, r), v[3] = {r.x, r.y, r.z};
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                A[i * 3 + j] += (i == j ? rr : 0) - v[i] * v[j];
        b[0] += c.x, b[1] += c.y, b[2] += c.z;
    }
    double d = det3(A);
    for (int i = 0; i < 3; i++) {
        double M[9];
        memcpy(M, A, sizeof M);
        for (int r = 0; r < 3; r++)
            M[r * 3 + i] = b[r];
        w[i] = det3(M) / d;
    }
    double s = 0;
    for (int k = 0; k < N; k++) {
        poise_vec3 q = poise_v3_add(rg[k], poise_v3_cross(poise_v3(w[0], w[1], w[2]), rg[k]));
        poise_vec2 pix = grid_pixel(g, k);
        double px[2];
        if (poise_camera_project_cam(e, q, px, NULL))
            return poise_error_set(err, "camera %s: pixel (%.0f, %.0f) does not project back",
                                   e->name, pix.x, pix.y);
        double dist = hypot(px[0] - pix.x, px[1] - pix.y);
        out->model_worst_px = fmax(out->model_worst_px, dist);
        s += dist * dist;
    }
    out->model_rms_px = sqrt(s / N);
    return 0;
}
