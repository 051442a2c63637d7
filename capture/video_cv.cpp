// Video files through OpenCV's videoio (FFMPEG backend) behind capture/poise/video.h.
#include "poise/video.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

struct poise_video_writer {
    cv::VideoWriter vw;
    std::string path, tmp;
    int width, height;
    cv::Mat bgr; // conversion scratch
};

struct poise_video_reader {
    cv::VideoCapture vc;
    std::string path;
    int width, height, count;
    double fps;
    cv::Mat frame, grey;
};

static bool ends_with(const std::string &s, const char *suffix) {
    size_t n = std::strlen(suffix);
    return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

extern "C" int poise_video_writer_open(const char *path, int width, int height, double fps,
                                       int quality, poise_video_writer **out, poise_error *err) {
    *out = nullptr;
    std::string p(path);
    if (!ends_with(p, ".avi"))
        return poise_error_set(err, "%s: video output must be an MJPG .avi file", path);
    if (width < 1 || height < 1 || !(fps > 0))
        return poise_error_set(err, "%s: bad video format %dx%d at %g fps", path, width, height,
                               fps);
    poise_video_writer *w = new (std::nothrow) poise_video_writer();
    if (!w) return poise_error_set(err, "%s: out of memory", path);
    w->path = p;
    w->tmp = p + ".tmp" + std::to_string(static_cast<long>(getpid())) + ".avi";
    w->width = width, w->height = height;
    try {
        w->vw.open(w->tmp, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps,
                   cv::Size(width, height), true);
        if (w->vw.isOpened() && quality > 0)
            w->vw.set(cv::VIDEOWRITER_PROP_QUALITY, quality > 100 ? 100 : quality);
    } catch (const cv::Exception &e) {
        std::remove(w->tmp.c_str());
        delete w;
        return poise_error_set(err, "%s: cannot open video writer: %s", path, e.what());
    }
    if (!w->vw.isOpened()) {
        std::remove(w->tmp.c_str());
        delete w;
        return poise_error_set(err, "%s: cannot open an MJPG video writer (FFMPEG backend)", path);
    }
    *out = w;
    return 0;
}

static int write_mat(poise_video_writer *w, const cv::Mat &bgr, poise_error *err) {
    try {
        w->vw.write(bgr);
    } catch (const cv::Exception &e) {
        return poise_error_set(err, "%s: cannot write frame: %s", w->path.c_str(), e.what());
    }
    return 0;
}

extern "C" int poise_video_writer_write_gray(poise_video_writer *w, const poise_image *frame,
                                             poise_error *err) {
    if (frame->width != w->width || frame->height != w->height)
        return poise_error_set(err, "%s: frame is %dx%d, the video is %dx%d", w->path.c_str(),
                               frame->width, frame->height, w->width, w->height);
    cv::Mat g(frame->height, frame->width, CV_8UC1, frame->data, frame->stride);
    cv::cvtColor(g, w->bgr, cv::COLOR_GRAY2BGR);
    return write_mat(w, w->bgr, err);
}

extern "C" int poise_video_writer_write_rgb(poise_video_writer *w, const uint8_t *rgb, int stride,
                                            poise_error *err) {
    cv::Mat m(w->height, w->width, CV_8UC3, const_cast<uint8_t *>(rgb), stride);
    cv::cvtColor(m, w->bgr, cv::COLOR_RGB2BGR);
    return write_mat(w, w->bgr, err);
}

extern "C" int poise_video_writer_close(poise_video_writer *w, poise_error *err) {
    int rc = 0;
    try {
        w->vw.release();
    } catch (const cv::Exception &e) {
        rc = poise_error_set(err, "%s: cannot finish video: %s", w->path.c_str(), e.what());
    }
    if (rc == 0 && std::rename(w->tmp.c_str(), w->path.c_str()) != 0)
        rc = poise_error_set(err, "%s: cannot rename %s into place: %s", w->path.c_str(),
                             w->tmp.c_str(), std::strerror(errno));
    if (rc) std::remove(w->tmp.c_str());
    delete w;
    return rc;
}

extern "C" void poise_video_writer_abort(poise_video_writer *w) {
    if (!w) return;
    try {
        w->vw.release();
    } catch (const cv::Exception &) {
    }
    std::remove(w->tmp.c_str());
    delete w;
}

extern "C" int poise_video_reader_open(const char *path, poise_video_reader **out,
                                       poise_error *err) {
    *out = nullptr;
    FILE *fp = std::fopen(path, "rb");
    if (!fp) return poise_error_set(err, "%s: cannot open: %s", path, std::strerror(errno));
    std::fclose(fp);
    poise_video_reader *r = new (std::nothrow) poise_video_reader();
    if (!r) return poise_error_set(err, "%s: out of memory", path);
    r->path = path;
    try {
        r->vc.open(path, cv::CAP_FFMPEG);
    } catch (const cv::Exception &e) {
        delete r;
        return poise_error_set(err, "%s: cannot open video: %s", path, e.what());
    }
    if (!r->vc.isOpened()) {
        delete r;
        return poise_error_set(err, "%s: not a video the FFMPEG backend can decode", path);
    }
    r->width = static_cast<int>(r->vc.get(cv::CAP_PROP_FRAME_WIDTH));
    r->height = static_cast<int>(r->vc.get(cv::CAP_PROP_FRAME_HEIGHT));
    r->fps = r->vc.get(cv::CAP_PROP_FPS);
    r->count = static_cast<int>(r->vc.get(cv::CAP_PROP_FRAME_COUNT));
    *out = r;
    return 0;
}

extern "C" int poise_video_reader_width(const poise_video_reader *r) {
    return r->width;
}
extern "C" int poise_video_reader_height(const poise_video_reader *r) {
    return r->height;
}
extern "C" double poise_video_reader_fps(const poise_video_reader *r) {
    return r->fps;
}
extern "C" int poise_video_reader_frame_count(const poise_video_reader *r) {
    return r->count;
}

extern "C" int poise_video_reader_read_gray(poise_video_reader *r, poise_image *frame,
                                            poise_error *err) {
    try {
        if (!r->vc.read(r->frame) || r->frame.empty()) return 0;
        if (r->frame.channels() == 3)
            cv::cvtColor(r->frame, r->grey, cv::COLOR_BGR2GRAY);
        else if (r->frame.channels() == 4)
            cv::cvtColor(r->frame, r->grey, cv::COLOR_BGRA2GRAY);
        else
            r->grey = r->frame;
    } catch (const cv::Exception &e) {
        return poise_error_set(err, "%s: cannot decode frame: %s", r->path.c_str(), e.what());
    }
    const cv::Mat &g = r->grey;
    if (!frame->data || frame->width != g.cols || frame->height != g.rows) {
        std::free(frame->data);
        frame->data = static_cast<uint8_t *>(std::malloc(static_cast<size_t>(g.cols) * g.rows));
        if (!frame->data) {
            std::memset(frame, 0, sizeof *frame);
            return poise_error_set(err, "%s: out of memory", r->path.c_str());
        }
        frame->width = g.cols, frame->height = g.rows, frame->stride = g.cols;
    }
    for (int y = 0; y < g.rows; y++)
        std::memcpy(frame->data + static_cast<size_t>(y) * frame->stride, g.ptr(y), g.cols);
    return 1;
}

extern "C" void poise_video_reader_close(poise_video_reader *r) {
    delete r;
}
