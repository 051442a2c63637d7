/* Video files through OpenCV's videoio (FFMPEG backend), behind a C header: no OpenCV
 * type crosses it. Writes Motion-JPEG in an AVI container (".avi"); reads anything the
 * FFMPEG backend decodes. Frames are 8-bit grey (poise/image.h) or packed RGB.
 *
 * Handles are opaque and owned by the caller (close or abort exactly once). A handle
 * is used by one thread at a time; different handles are independent. */
#ifndef POISE_VIDEO_H
#define POISE_VIDEO_H

#include <stdint.h>

#include "poise/error.h"
#include "poise/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct poise_video_writer poise_video_writer;
typedef struct poise_video_reader poise_video_reader;

/* Opens an MJPG .avi writer for frames of width x height at fps (frames/s, > 0).
 * `path` must end in ".avi". The video is written to a temporary file next to path
 * ("<path>.tmp<pid>.avi") and renamed over path by poise_video_writer_close, so a
 * failed run never leaves a half-written video. quality 1..100 is the JPEG quality
 * when the backend honours it (values outside are clamped; 0 = backend default).
 * 0 on success; on failure *out is NULL and err names the file. */
int poise_video_writer_open(const char *path, int width, int height, double fps, int quality,
                            poise_video_writer **out, poise_error *err);

/* Appends one grey frame (its size must match the writer's). 0 on success. */
int poise_video_writer_write_gray(poise_video_writer *w, const poise_image *frame,
                                  poise_error *err);

/* Appends one packed RGB frame (3 bytes per pixel, R first; row stride in bytes). */
int poise_video_writer_write_rgb(poise_video_writer *w, const uint8_t *rgb, int stride,
                                 poise_error *err);

/* Finishes the file and renames it into place; frees w. 0 on success; on failure the
 * temporary file is removed and the old file at path (if any) is untouched. */
int poise_video_writer_close(poise_video_writer *w, poise_error *err);

/* Discards the video (removes the temporary file) and frees w. Safe with NULL. */
void poise_video_writer_abort(poise_video_writer *w);

/* Opens a video for reading. 0 on success; on failure *out is NULL and err says why
 * (missing file, no decoder). */
int poise_video_reader_open(const char *path, poise_video_reader **out, poise_error *err);

/* Frame size, frames per second, and frame count as the container reports it (may be
 * an estimate for some containers; exact for our MJPG .avi). */
int poise_video_reader_width(const poise_video_reader *r);
int poise_video_reader_height(const poise_video_reader *r);
double poise_video_reader_fps(const poise_video_reader *r);
int poise_video_reader_frame_count(const poise_video_reader *r);

/* Reads the next frame as grey into *frame (allocated or reallocated here; free with
 * poise_image_free; pass a zeroed image the first time). Returns 1 when a frame was
 * read, 0 at the end of the video, -1 on error (err says why). */
int poise_video_reader_read_gray(poise_video_reader *r, poise_image *frame, poise_error *err);

/* Closes and frees. Safe with NULL. */
void poise_video_reader_close(poise_video_reader *r);

#ifdef __cplusplus
}
#endif
#endif
