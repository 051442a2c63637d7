/* Pinhole + OpenCV distortion camera model (capture/poise/camera.h). */
#include "poise/camera.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

void poise_camera_init(poise_camera *cam, const char *name, int width, int height, double hfov) {
    memset(cam, 0, sizeof *cam);
    snprintf(cam->name, sizeof cam->name, "%s", name ? name : "");
    cam->width = width, cam->height = height;
    double f = 0.5 * width / tan(0.5 * hfov);
    cam->fx = cam->fy = f;
    cam->cx = 0.5 * (width - 1), cam->cy = 0.5 * (height - 1);
    cam->R = poise_mat3_identity();
}

void poise_camera_look_at(poise_camera *cam, poise_vec3 eye, poise_vec3 target, poise_vec3 up) {
    poise_vec3 z = poise_v3_sub(target, eye);
    if (poise_v3_norm(z) < 1e-12) z = poise_v3(0, 0, 1);
    z = poise_v3_normalize(z);
    /* Right-handed camera frame with image y down: x = z cross up is image right, and
     * y = z cross x is then image down, as close to -up as the view direction allows. */
    poise_vec3 x = poise_v3_cross(z, up);
    if (poise_v3_norm(x) < 1e-9) x = poise_v3_cross(z, poise_v3(0, 0, 1));
    if (poise_v3_norm(x) < 1e-9) x = poise_v3_cross(z, poise_v3(1, 0, 0));
    x = poise_v3_normalize(x);
    poise_vec3 y = poise_v3_cross(z, x);
    poise_mat3 R = {{x.x, x.y, x.z, y.x, y.y, y.z, z.x, z.y, z.z}};
    cam->R = R;
    cam->t = poise_v3_scale(poise_mat3_apply(R, eye), -1.0);
}

poise_vec3 poise_camera_centre(const poise_camera *cam) {
    return poise_v3_scale(poise_mat3_apply(poise_mat3_transpose(cam->R), cam->t), -1.0);
}

poise_vec3 poise_camera_to_cam(const poise_camera *cam, poise_vec3 world) {
    return poise_v3_add(poise_mat3_apply(cam->R, world), cam->t);
}

poise_vec2 poise_camera_distort(const poise_camera *cam, poise_vec2 xn, double J[4]) {
    const double k1 = cam->dist[0], k2 = cam->dist[1], p1 = cam->dist[2], p2 = cam->dist[3],
                 k3 = cam->dist[4];
    double x = xn.x, y = xn.y;
    double r2 = x * x + y * y;
    double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    poise_vec2 d = {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                    y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
    if (J) {
        double dradial_dr2 = k1 + r2 * (2 * k2 + 3 * k3 * r2);
        /* d r2 / dx = 2x, d r2 / dy = 2y */
        J[0] = radial + x * dradial_dr2 * 2 * x + 2 * p1 * y + p2 * 6 * x;
        J[1] = x * dradial_dr2 * 2 * y + 2 * p1 * x + p2 * 2 * y;
        J[2] = y * dradial_dr2 * 2 * x + p1 * 2 * x + 2 * p2 * y;
        J[3] = radial + y * dradial_dr2 * 2 * y + p1 * 6 * y + 2 * p2 * x;
    }
    return d;
}

int poise_camera_undistort(const poise_camera *cam, poise_vec2 xd, poise_vec2 *xn) {
    poise_vec2 x = xd;
    for (int it = 0; it < 50; it++) {
        double J[4];
        poise_vec2 f = poise_camera_distort(cam, x, J);
        double ex = f.x - xd.x, ey = f.y - xd.y;
        if (fabs(ex) < 1e-14 && fabs(ey) < 1e-14) {
            *xn = x;
            return 0;
        }
        double det = J[0] * J[3] - J[1] * J[2];
        if (!(fabs(det) > 1e-12)) break;
        double dx = (J[3] * ex - J[1] * ey) / det, dy = (-J[2] * ex + J[0] * ey) / det;
        /* Damp long steps: far outside the lens's valid region Newton can jump. */
        double step = hypot(dx, dy), lim = 0.5 * (1 + hypot(x.x, x.y));
        if (step > lim) dx *= lim / step, dy *= lim / step;
        x.x -= dx, x.y -= dy;
    }
    *xn = x;
    poise_vec2 f = poise_camera_distort(cam, x, NULL);
    return hypot(f.x - xd.x, f.y - xd.y) < 1e-9 ? 0 : -1;
}

poise_vec2 poise_camera_pixel_to_distorted(const poise_camera *cam, poise_vec2 px) {
    poise_vec2 d = {(px.x - cam->cx) / cam->fx, (px.y - cam->cy) / cam->fy};
    return d;
}

poise_vec2 poise_camera_distorted_to_pixel(const poise_camera *cam, poise_vec2 xd) {
    poise_vec2 p = {cam->fx * xd.x + cam->cx, cam->fy * xd.y + cam->cy};
    return p;
}

int poise_camera_project_cam(const poise_camera *cam, poise_vec3 p, double px[2], double J[6]) {
    int front = p.z > 1e-9;
    if (p.z == 0) {
        if (px) px[0] = px[1] = NAN;
        if (J)
            for (int i = 0; i < 6; i++)
                J[i] = NAN;
        return -1;
    }
    double iz = 1.0 / p.z;
    poise_vec2 xn = {p.x * iz, p.y * iz};
    double D[4];
    poise_vec2 xd = poise_camera_distort(cam, xn, J ? D : NULL);
    if (px) px[0] = cam->fx * xd.x + cam->cx, px[1] = cam->fy * xd.y + cam->cy;
    if (J) {
        /* d xn / d p = [1/z 0 -x/z^2; 0 1/z -y/z^2] */
        double N[6] = {iz, 0, -xn.x * iz, 0, iz, -xn.y * iz};
        for (int c = 0; c < 3; c++) {
            J[c] = cam->fx * (D[0] * N[c] + D[1] * N[3 + c]);
            J[3 + c] = cam->fy * (D[2] * N[c] + D[3] * N[3 + c]);
        }
    }
    return front ? 0 : -1;
}

int poise_camera_project(const poise_camera *cam, poise_vec3 world, double px[2], double J[6]) {
    poise_vec3 p = poise_camera_to_cam(cam, world);
    if (!J) return poise_camera_project_cam(cam, p, px, NULL);
    double Jc[6];
    int rc = poise_camera_project_cam(cam, p, px, Jc);
    /* d p_cam / d world = R */
    for (int r = 0; r < 2; r++)
        for (int c = 0; c < 3; c++)
            J[3 * r + c] = Jc[3 * r] * cam->R.m[c] + Jc[3 * r + 1] * cam->R.m[3 + c] +
                           Jc[3 * r + 2] * cam->R.m[6 + c];
    return rc;
}

int poise_camera_validate(const poise_camera *cam, poise_error *err) {
    if (cam->width < 1 || cam->width > 65536 || cam->height < 1 || cam->height > 65536)
        return poise_error_set(err, "image size %dx%d: width and height must be 1..65536",
                               cam->width, cam->height);
    if (!(isfinite(cam->fx) && cam->fx > 0) || !(isfinite(cam->fy) && cam->fy > 0))
        return poise_error_set(err, "focal lengths fx=%g fy=%g: expected finite values > 0",
                               cam->fx, cam->fy);
    if (!isfinite(cam->cx) || !isfinite(cam->cy) || fabs(cam->cx) > 10.0 * cam->width ||
        fabs(cam->cy) > 10.0 * cam->height)
        return poise_error_set(err,
                               "principal point (%g, %g): expected finite, near the %dx%d image",
                               cam->cx, cam->cy, cam->width, cam->height);
    for (int i = 0; i < 5; i++)
        if (!isfinite(cam->dist[i])) return poise_error_set(err, "dist[%d] is not finite", i);
    /* Bounds far beyond any real lens (found by fuzz_rig: k2 = 5e84 passed and sent
     * points a rounding error off the axis 1e10 pixels away). */
    for (int i = 0; i < 5; i++) {
        int tangential = i == 2 || i == 3;
        double limit = tangential ? 1.0 : 1000.0;
        if (fabs(cam->dist[i]) > limit)
            return poise_error_set(err,
                                   "dist[%d] = %g: expected |%s| <= %g (OpenCV order k1 k2 p1 p2 "
                                   "k3; larger values describe no real lens)",
                                   i, cam->dist[i],
                                   (const char *[]){"k1", "k2", "p1", "p2", "k3"}[i], limit);
    }
    for (int i = 0; i < 9; i++)
        if (!isfinite(cam->R.m[i])) return poise_error_set(err, "R[%d] is not finite", i);
    poise_mat3 RRt = poise_mat3_mul(cam->R, poise_mat3_transpose(cam->R));
    double worst = 0;
    for (int i = 0; i < 9; i++) {
        double e = fabs(RRt.m[i] - (i % 4 == 0 ? 1.0 : 0.0));
        if (e > worst) worst = e;
    }
    const double *m = cam->R.m;
    double det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
                 m[2] * (m[3] * m[7] - m[4] * m[6]);
    if (worst > 1e-6 || det < 0)
        return poise_error_set(err,
                               "R is not a rotation (|R R^T - I| = %.3g, det = %.6g; expected an "
                               "orthonormal matrix with det +1, row-major)",
                               worst, det);
    if (!isfinite(cam->t.x) || !isfinite(cam->t.y) || !isfinite(cam->t.z))
        return poise_error_set(err, "t is not finite");
    return 0;
}
