/* Grey images and image files (decoded through OpenCV's imgcodecs, behind this C
 * header: no OpenCV type crosses it). */
#ifndef POISE_IMAGE_H
#define POISE_IMAGE_H

#include <stdint.h>

#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* An 8-bit grey image, rows top to bottom, pixel (x, y) at data[y * stride + x].
 * Owns data; free with poise_image_free. */
typedef struct poise_image {
    int width, height, stride;
    uint8_t *data;
} poise_image;

/* Reads any image file OpenCV can decode (PNG, JPEG, PGM, ...) as grey (colour
 * converted with OpenCV's BGR->grey weights). 0 on success; on failure err names
 * the file and the reason (missing, not an image). */
int poise_image_load_gray(const char *path, poise_image *img, poise_error *err);

/* Writes a grey image (format from the extension: .png, .pgm, .jpg), atomically.
 * 0 on success. */
int poise_image_save_gray(const char *path, const poise_image *img, poise_error *err);

/* Writes a packed RGB image (3 bytes per pixel, R first, `stride` bytes per row; format
 * from the extension: .png, .jpg, .ppm), atomically. 0 on success. */
int poise_image_save_rgb(const char *path, int width, int height, int stride, const uint8_t *rgb,
                         poise_error *err);

void poise_image_free(poise_image *img);

/* The OpenCV version string the bridge was built against, e.g. "4.6.0". */
const char *poise_opencv_version(void);

#ifdef __cplusplus
}
#endif
#endif
