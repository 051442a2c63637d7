// Grey MJPG decoding for the tracker (capture/track_decode.h). No OpenCV type
// crosses the header.
#include "track_decode.h"

#include <cstdlib>
#include <cstring>
#include <new>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

struct track_mjpg_reader {
    cv::VideoCapture vc;
    cv::Mat packet;
    std::string path;
};

extern "C" int track_mjpg_open(const char *path, track_mjpg_reader **out, poise_error *err) {
    *out = nullptr;
    track_mjpg_reader *r = new (std::nothrow) track_mjpg_reader();
    if (!r) return poise_error_set(err, "%s: out of memory", path);
    r->path = path;
    try {
        if (!r->vc.open(path, cv::CAP_FFMPEG)) {
            delete r;
            return 1;
        }
        int fourcc = static_cast<int>(r->vc.get(cv::CAP_PROP_FOURCC));
        const int mjpg = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
        if (fourcc != mjpg || !r->vc.set(cv::CAP_PROP_FORMAT, -1)) {
            delete r;
            return 1;
        }
    } catch (const cv::Exception &) {
        delete r;
        return 1;
    }
    *out = r;
    return 0;
}

extern "C" int track_mjpg_read_gray(track_mjpg_reader *r, poise_image *frame, poise_error *err) {
    try {
        if (!r->vc.grab() || !r->vc.retrieve(r->packet) || r->packet.empty()) return 0;
        cv::Mat dst;
        if (frame->data)
            dst = cv::Mat(frame->height, frame->width, CV_8UC1, frame->data,
                          static_cast<size_t>(frame->stride));
        cv::Mat got = cv::imdecode(r->packet, cv::IMREAD_GRAYSCALE, &dst);
        if (got.empty() || got.type() != CV_8UC1)
            return poise_error_set(err, "%s: cannot decode a JPEG frame", r->path.c_str());
        if (got.data == frame->data) return 1; /* decoded in place */
        if (!frame->data || frame->width != got.cols || frame->height != got.rows) {
            std::free(frame->data);
            frame->data =
                static_cast<uint8_t *>(std::malloc(static_cast<size_t>(got.cols) * got.rows));
            if (!frame->data) {
                std::memset(frame, 0, sizeof *frame);
                return poise_error_set(err, "%s: out of memory", r->path.c_str());
            }
            frame->width = got.cols, frame->height = got.rows, frame->stride = got.cols;
        }
        for (int y = 0; y < got.rows; y++)
            std::memcpy(frame->data + static_cast<size_t>(y) * frame->stride, got.ptr(y),
                        static_cast<size_t>(got.cols));
    } catch (const cv::Exception &e) {
        return poise_error_set(err, "%s: cannot decode frame: %s", r->path.c_str(), e.what());
    }
    return 1;
}

extern "C" void track_mjpg_close(track_mjpg_reader *r) {
    delete r;
}
