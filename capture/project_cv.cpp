// cv::projectPoints behind capture/poise/project_cv.h (the reference for test_camera).
#include "poise/project_cv.h"

#include "poise/image.h"

#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

extern "C" int poise_cv_project_points(const poise_camera *cam, const poise_vec3 *world, int n,
                                       double *px, poise_error *err) {
    try {
        cv::Matx33d R;
        for (int i = 0; i < 9; i++)
            R.val[i] = cam->R.m[i];
        cv::Vec3d rvec, tvec(cam->t.x, cam->t.y, cam->t.z);
        cv::Rodrigues(R, rvec);
        cv::Matx33d K(cam->fx, 0, cam->cx, 0, cam->fy, cam->cy, 0, 0, 1);
        std::vector<double> dist(cam->dist, cam->dist + 5);
        std::vector<cv::Point3d> obj(static_cast<size_t>(n));
        for (int i = 0; i < n; i++)
            obj[i] = cv::Point3d(world[i].x, world[i].y, world[i].z);
        std::vector<cv::Point2d> img;
        cv::projectPoints(obj, rvec, tvec, K, dist, img);
        for (int i = 0; i < n; i++)
            px[2 * i] = img[i].x, px[2 * i + 1] = img[i].y;
    } catch (const cv::Exception &e) {
        return poise_error_set(err, "cv::projectPoints: %s", e.what());
    }
    return 0;
}

// Here, not with the image codecs: the version is asked for without loading
// the media module (capture/media_loader.c).
extern "C" const char *poise_opencv_version(void) {
    return CV_VERSION;
}
