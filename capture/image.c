/* poise_image_free (poise/image.h): an image is a plain malloc'd buffer, whoever
 * filled it, so freeing one needs neither OpenCV nor the media module
 * (capture/media_loader.c). */
#include <stdlib.h>
#include <string.h>

#include "poise/image.h"

void poise_image_free(poise_image *img) {
    free(img->data);
    memset(img, 0, sizeof *img);
}
