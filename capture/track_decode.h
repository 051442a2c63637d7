/* Grey decoding of MJPG videos for the tracker (private to capture/track*.c).
 *
 * poise_video_reader (capture/video_cv.cpp) decodes through FFmpeg to BGR and then
 * converts to grey. For MJPG, the tracker instead takes each frame's JPEG packet
 * as stored (OpenCV's raw mode, CAP_PROP_FORMAT = -1) and has libjpeg decode the
 * luma alone (cv::imdecode with IMREAD_GRAYSCALE: no chroma IDCT, upsampling or
 * colour conversion), straight into the frame buffer. JPEG's luma is the same
 * weighted sum as OpenCV's BGR2GRAY, so frames differ from the BGR path by
 * rounding only (at most a few grey levels). */
#ifndef POISE_TRACK_DECODE_H
#define POISE_TRACK_DECODE_H

#include "poise/error.h"
#include "poise/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct track_mjpg_reader track_mjpg_reader;

/* Opens path for grey MJPG decoding. Returns 0 (*out set), 1 when the video is not
 * MJPG or raw packets are unavailable (*out NULL: use poise_video_reader), -1 on
 * out of memory. */
int track_mjpg_open(const char *path, track_mjpg_reader **out, poise_error *err);

/* Next frame into *frame (reallocated when its size differs): 1, 0 at the end, -1
 * when a packet does not decode (err set). */
int track_mjpg_read_gray(track_mjpg_reader *r, poise_image *frame, poise_error *err);

void track_mjpg_close(track_mjpg_reader *r);

#ifdef __cplusplus
}
#endif
#endif
