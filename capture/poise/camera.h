/* The camera model: pinhole + OpenCV radial/tangential distortion (k1, k2, p1, p2, k3).
 *
 * Frames and units (DESIGN.md "Conventions"):
 * - World: metres, right-handed, Y up, floor y = 0.
 * - Camera: x_cam = R * x_world + t (OpenCV convention): +x right in the image, +y down,
 *   +z forward along the optical axis. The camera centre in the world is -R^T t.
 * - Pixels: OpenCV pixel-centre convention: the CENTRE of pixel (0,0) is at (0,0), so the
 *   image spans [-0.5, width-0.5] x [-0.5, height-0.5]. (AprilTag 3.3 reports corners with
 *   (0,0) at the top-left corner of the first pixel: OpenCV = AprilTag - 0.5; see
 *   tests/unit/test_deps_apriltag.c and tests/unit/test_render_tags.c.)
 * - Distortion acts on normalised coordinates (x, y) = (X/Z, Y/Z), exactly as
 *   cv::projectPoints with a 5-vector (k1, k2, p1, p2, k3):
 *     r2 = x^2 + y^2, radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
 *     xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
 *     yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
 *     u = fx xd + cx, v = fy yd + cy   (no skew)
 * Plain data; every function is pure and reentrant. */
#ifndef POISE_CAMERA_H
#define POISE_CAMERA_H

#include "poise/error.h"
#include "poise/math.h"

#ifdef __cplusplus
extern "C" {
#endif

#define POISE_CAMERA_NAME_MAX 64

typedef struct poise_camera {
    char name[POISE_CAMERA_NAME_MAX]; /* NUL-terminated, e.g. "cam0" */
    int width, height;                /* image size, pixels */
    double fx, fy, cx, cy;            /* focal lengths and principal point, pixels */
    double dist[5];                   /* k1, k2, p1, p2, k3 (OpenCV order) */
    poise_mat3 R;                     /* world -> camera rotation, row-major */
    poise_vec3 t;                     /* world -> camera translation, metres */
} poise_camera;

/* A distortion-free camera at the world origin looking along +Z (R = I, t = 0):
 * name, size, and a horizontal field of view (radians, (0, pi)); fx = fy, principal
 * point at the image centre ((width-1)/2, (height-1)/2). */
void poise_camera_init(poise_camera *cam, const char *name, int width, int height, double hfov);

/* Places the camera at `eye` (world, metres) looking at `target`, with `up` (world) as
 * close to the image's -y as possible (up = (0,1,0) gives a level camera). Sets R and
 * t; intrinsics are untouched. eye == target or up parallel to the view direction
 * leave the camera looking along the best available direction (never NaN). */
void poise_camera_look_at(poise_camera *cam, poise_vec3 eye, poise_vec3 target, poise_vec3 up);

/* Camera centre in the world, -R^T t (metres). */
poise_vec3 poise_camera_centre(const poise_camera *cam);

/* World point -> camera frame: R * p + t. */
poise_vec3 poise_camera_to_cam(const poise_camera *cam, poise_vec3 world);

/* Applies the distortion to normalised coordinates xn = (X/Z, Y/Z). If J is not NULL it
 * receives d(xd)/d(xn), 2x2 row-major. */
poise_vec2 poise_camera_distort(const poise_camera *cam, poise_vec2 xn, double J[4]);

/* Inverse of poise_camera_distort by Newton iteration (converges to ~1e-12 in a few
 * steps inside the image for realistic lenses). Returns 0 on convergence, -1 if it did
 * not converge (the best estimate is still written to *xn). */
int poise_camera_undistort(const poise_camera *cam, poise_vec2 xd, poise_vec2 *xn);

/* Pixel (OpenCV pixel-centre convention) <-> distorted normalised coordinates. */
poise_vec2 poise_camera_pixel_to_distorted(const poise_camera *cam, poise_vec2 px);
poise_vec2 poise_camera_distorted_to_pixel(const poise_camera *cam, poise_vec2 xd);

/* Projects a world point to pixels (OpenCV pixel-centre convention, distortion applied;
 * same result as cv::projectPoints). px may be NULL. If J is not NULL it receives
 * d(pixel)/d(world point), 2x3 row-major (pixels per metre). Returns 0 when the point is
 * in front of the camera (z_cam > 1e-9) and -1 otherwise (px and J are still written
 * with the formula's value when z_cam != 0; do not use them). */
int poise_camera_project(const poise_camera *cam, poise_vec3 world, double px[2], double J[6]);

/* Same for a point already in the camera frame. */
int poise_camera_project_cam(const poise_camera *cam, poise_vec3 p_cam, double px[2], double J[6]);

/* Checks that a camera is usable: width, height in [1, 65536], fx, fy > 0 and finite,
 * cx, cy finite (within 10 image widths/heights of the image), distortion finite, R a
 * rotation (|R R^T - I| < 1e-6, det +1), t finite. 0 if valid; else -1 with err saying
 * which field is wrong and why (no file context: callers prefix it). */
int poise_camera_validate(const poise_camera *cam, poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
