/* OpenCV's own projection, behind a C header: the reference our camera model
 * (poise/camera.h) is tested against. Not used on any production path. */
#ifndef POISE_PROJECT_CV_H
#define POISE_PROJECT_CV_H

#include "poise/camera.h"
#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Projects n world points with cv::projectPoints (rvec from cam->R by cv::Rodrigues,
 * tvec = cam->t, camera matrix from fx, fy, cx, cy, distortion (k1, k2, p1, p2, k3)).
 * px receives 2n doubles (u, v), OpenCV pixel-centre convention. 0 on success; -1 with
 * err if OpenCV throws. */
int poise_cv_project_points(const poise_camera *cam, const poise_vec3 *world, int n, double *px,
                            poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
