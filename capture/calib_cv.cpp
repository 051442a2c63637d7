// The OpenCV bridge for calibration (behind capture/poise/calib.h): intrinsics with
// cv::calibrateCamera, chessboard corners, board pose with cv::solvePnP.
// No OpenCV type crosses the header.
#include "poise/calib.h"

#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace {

cv::Mat camera_matrix(const poise_camera *cam) {
    cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
    K.at<double>(0, 0) = cam->fx, K.at<double>(1, 1) = cam->fy;
    K.at<double>(0, 2) = cam->cx, K.at<double>(1, 2) = cam->cy;
    return K;
}

cv::Mat dist_coeffs(const poise_camera *cam) {
    cv::Mat d(1, 5, CV_64F);
    for (int i = 0; i < 5; i++)
        d.at<double>(0, i) = cam->dist[i];
    return d;
}

} // namespace

extern "C" int poise_calib_find_chessboard(const poise_board *board, const poise_image *img,
                                           int frame, poise_calib_view *v, poise_error *err) {
    std::memset(v, 0, sizeof *v);
    v->frame = frame;
    if (board->type != POISE_BOARD_CHESSBOARD)
        return poise_error_set(err, "find_chessboard: the board is not a chessboard");
    cv::Mat m(img->height, img->width, CV_8UC1, img->data, img->stride);
    cv::Size pattern(board->cols, board->rows);
    std::vector<cv::Point2f> corners;
    try {
        bool found = cv::findChessboardCorners(
            m, pattern, corners,
            cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
        if (!found || corners.size() != (size_t)(board->cols * board->rows)) return 0;
        cv::cornerSubPix(
            m, corners, cv::Size(11, 11), cv::Size(-1, -1),
            cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
    } catch (const cv::Exception &e) {
        return poise_error_set(err, "chessboard detection failed: %s", e.what());
    }
    int n = (int)corners.size();
    v->object = static_cast<poise_vec3 *>(std::malloc(n * sizeof *v->object));
    v->pixels = static_cast<double(*)[2]>(std::malloc(n * sizeof *v->pixels));
    if (!v->object || !v->pixels) {
        poise_calib_view_free(v);
        return poise_error_set(err, "out of memory");
    }
    for (int k = 0; k < n; k++) {
        v->object[k] = poise_board_chess_corner(board, k);
        v->pixels[k][0] = corners[k].x, v->pixels[k][1] = corners[k].y;
    }
    v->npoints = n;
    return 1;
}

extern "C" int poise_calib_intrinsics_cv(const poise_calib_view *const *views, int nviews,
                                         const poise_calib_options *opts, poise_camera *cam,
                                         double *rms_px, double *per_view_rms, poise_error *err) {
    if (nviews < 3)
        return poise_error_set(err,
                               "%s: %d usable views: intrinsics need at least 3 (better "
                               "15 or more, tilted, covering the image)",
                               cam->name, nviews);
    std::vector<std::vector<cv::Point3f>> obj(nviews);
    std::vector<std::vector<cv::Point2f>> img(nviews);
    for (int i = 0; i < nviews; i++) {
        for (int k = 0; k < views[i]->npoints; k++) {
            const poise_vec3 &p = views[i]->object[k];
            obj[i].emplace_back((float)p.x, (float)p.y, (float)p.z);
            img[i].emplace_back((float)views[i]->pixels[k][0], (float)views[i]->pixels[k][1]);
        }
    }
    int flags = 0;
    if (opts->fix_k3) flags |= cv::CALIB_FIX_K3;
    if (opts->fix_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
    if (opts->fix_aspect) flags |= cv::CALIB_FIX_ASPECT_RATIO;
    cv::Mat K, D, stdInt, stdExt, perView;
    std::vector<cv::Mat> rvecs, tvecs;
    double rms;
    try {
        if (opts->fix_aspect) K = cv::Mat::eye(3, 3, CV_64F);
        rms = cv::calibrateCamera(
            obj, img, cv::Size(cam->width, cam->height), K, D, rvecs, tvecs, stdInt, stdExt,
            perView, flags,
            cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, DBL_EPSILON));
    } catch (const cv::Exception &e) {
        return poise_error_set(err, "%s: cv::calibrateCamera failed: %s", cam->name, e.what());
    }
    if (!std::isfinite(rms)) return poise_error_set(err, "%s: calibration diverged", cam->name);
    cam->fx = K.at<double>(0, 0), cam->fy = K.at<double>(1, 1);
    cam->cx = K.at<double>(0, 2), cam->cy = K.at<double>(1, 2);
    for (int i = 0; i < 5; i++)
        cam->dist[i] = i < (int)D.total() ? D.at<double>(i) : 0.0;
    if (rms_px) *rms_px = rms;
    if (per_view_rms)
        for (int i = 0; i < nviews; i++)
            per_view_rms[i] = perView.at<double>(i);
    return 0;
}

extern "C" int poise_calib_solve_pnp(const poise_camera *cam, const poise_vec3 *object,
                                     const double (*pixels)[2], int n, poise_mat3 *R, poise_vec3 *t,
                                     double *rms_px, poise_error *err) {
    if (n < 4) return poise_error_set(err, "solvePnP: %d points, need at least 4", n);
    std::vector<cv::Point3d> obj(n);
    std::vector<cv::Point2d> img(n);
    bool planar = true;
    for (int k = 0; k < n; k++) {
        obj[k] = cv::Point3d(object[k].x, object[k].y, object[k].z);
        img[k] = cv::Point2d(pixels[k][0], pixels[k][1]);
        planar &= std::fabs(object[k].z) < 1e-12;
    }
    cv::Mat K = camera_matrix(cam), D = dist_coeffs(cam), rvec, tvec;
    try {
        bool ok = cv::solvePnP(obj, img, K, D, rvec, tvec, false,
                               planar ? cv::SOLVEPNP_IPPE : cv::SOLVEPNP_ITERATIVE);
        if (ok) ok = cv::solvePnP(obj, img, K, D, rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
        if (!ok) return poise_error_set(err, "solvePnP found no pose");
        cv::Mat Rm;
        cv::Rodrigues(rvec, Rm);
        for (int i = 0; i < 9; i++)
            R->m[i] = Rm.at<double>(i / 3, i % 3);
        *t = poise_v3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
        if (rms_px) {
            std::vector<cv::Point2d> proj;
            cv::projectPoints(obj, rvec, tvec, K, D, proj);
            double s = 0;
            for (int k = 0; k < n; k++) {
                double dx = proj[k].x - img[k].x, dy = proj[k].y - img[k].y;
                s += dx * dx + dy * dy;
            }
            *rms_px = std::sqrt(s / n);
        }
    } catch (const cv::Exception &e) {
        return poise_error_set(err, "solvePnP failed: %s", e.what());
    }
    return 0;
}
