/* libFuzzer harness for the BVH reader (poise_bvh_parse).
 *
 * Besides "no crash, no leak, no undefined behaviour" it checks the reader's
 * contract on every input: a failure names the input ("fuzz:<line>: ...") and
 * leaves the clip empty; a success can be written (poise_bvh_format) and read back
 * to the same joints and bit-identical world joint positions at every frame. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "poise/bvh.h"

static int same_number(double a, double b) {
    return a == b || (isnan(a) && isnan(b));
}

static void check_roundtrip(const poise_clip *clip) {
    char *text;
    size_t len;
    poise_error err;
    /* whatever the reader accepts, the writer must be able to write */
    if (poise_bvh_format(clip, NULL, &text, &len, &err)) abort();
    poise_bvh_read_options ro;
    poise_bvh_read_options_default(&ro);
    ro.unit = (int)clip->unit;
    poise_clip back;
    int rc = poise_bvh_parse(text, len, "fuzz-roundtrip", &ro, &back, &err);
    free(text);
    if (rc) abort();
    if (back.njoints != clip->njoints || back.nframes != clip->nframes ||
        back.frame_time != clip->frame_time)
        abort();
    for (int j = 0; j < clip->njoints; j++)
        if (strcmp(back.joints[j].name, clip->joints[j].name) ||
            back.joints[j].parent != clip->joints[j].parent ||
            back.joints[j].is_end_site != clip->joints[j].is_end_site)
            abort();
    poise_xform *a = malloc(sizeof *a * (size_t)clip->njoints);
    poise_xform *b = malloc(sizeof *b * (size_t)clip->njoints);
    if (!a || !b) abort();
    for (int f = 0; f < clip->nframes; f++) {
        poise_clip_world(clip, f, a);
        poise_clip_world(&back, f, b);
        for (int j = 0; j < clip->njoints; j++)
            if (!same_number(a[j].pos.x, b[j].pos.x) || !same_number(a[j].pos.y, b[j].pos.y) ||
                !same_number(a[j].pos.z, b[j].pos.z))
                abort();
    }
    free(a);
    free(b);
    poise_clip_free(&back);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    poise_bvh_read_options ro;
    poise_bvh_read_options_default(&ro);
    ro.max_frames = 100000; /* keeps single runs fast; the limit itself is tested */
    poise_clip clip;
    poise_error err;
    if (poise_bvh_parse((const char *)data, size, "fuzz", &ro, &clip, &err)) {
        if (strncmp(err.message, "fuzz:", 5) != 0) abort();
        if (clip.njoints || clip.joints || clip.motion || clip.nframes || clip.warnings) abort();
        return 0;
    }
    check_roundtrip(&clip);
    poise_clip_free(&clip);
    return 0;
}
