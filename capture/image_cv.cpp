// The OpenCV bridge: image decode/encode behind capture/poise/image.h. Part of
// the media module (capture/media_loader.c), loaded on first use.
#include "poise/image.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "poise/atomic_file.h"

extern "C" int poise_image_load_gray(const char *path, poise_image *img, poise_error *err) {
    std::memset(img, 0, sizeof *img);
    FILE *fp = std::fopen(path, "rb");
    if (!fp) return poise_error_set(err, "%s: cannot open: %s", path, std::strerror(errno));
    std::fclose(fp);
    cv::Mat m;
    try {
        m = cv::imread(path, cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception &e) {
        return poise_error_set(err, "%s: cannot decode image: %s", path, e.what());
    }
    if (m.empty()) return poise_error_set(err, "%s: not a readable image file", path);
    img->width = m.cols, img->height = m.rows, img->stride = m.cols;
    img->data = static_cast<uint8_t *>(std::malloc(static_cast<size_t>(m.cols) * m.rows));
    if (!img->data) return poise_error_set(err, "%s: out of memory", path);
    for (int y = 0; y < m.rows; y++)
        std::memcpy(img->data + y * m.cols, m.ptr(y), m.cols);
    return 0;
}

extern "C" int poise_image_save_gray(const char *path, const poise_image *img, poise_error *err) {
    std::string p(path);
    size_t dot = p.find_last_of('.');
    std::string ext = dot == std::string::npos ? ".png" : p.substr(dot);
    cv::Mat m(img->height, img->width, CV_8UC1, img->data, img->stride);
    std::vector<uchar> buf;
    try {
        if (!cv::imencode(ext, m, buf))
            return poise_error_set(err, "%s: cannot encode '%s' images", path, ext.c_str());
    } catch (const cv::Exception &e) {
        return poise_error_set(err, "%s: cannot encode image: %s", path, e.what());
    }
    return poise_atomic_write(path, buf.data(), buf.size(), err);
}

extern "C" int poise_image_save_rgb(const char *path, int width, int height, int stride,
                                    const uint8_t *rgb, poise_error *err) {
    std::string p(path);
    size_t dot = p.find_last_of('.');
    std::string ext = dot == std::string::npos ? ".png" : p.substr(dot);
    cv::Mat m(height, width, CV_8UC3, const_cast<uint8_t *>(rgb), stride), bgr;
    std::vector<uchar> buf;
    try {
        cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
        if (!cv::imencode(ext, bgr, buf))
            return poise_error_set(err, "%s: cannot encode '%s' images", path, ext.c_str());
    } catch (const cv::Exception &e) {
        return poise_error_set(err, "%s: cannot encode image: %s", path, e.what());
    }
    return poise_atomic_write(path, buf.data(), buf.size(), err);
}
