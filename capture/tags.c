/* AprilTag detection wrapper (capture/poise/tags.h). */
#include "poise/tags.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* AprilTag 3.3 puts (0,0) at the top-left corner of the first pixel; poise uses
 * OpenCV pixel centres (tests/unit/test_deps_apriltag.c measured it). */
#define APRILTAG_TO_POISE (-0.5)

typedef struct family_entry {
    const char *name;
    apriltag_family_t *(*create)(void);
    void (*destroy)(apriltag_family_t *);
} family_entry;

static const family_entry families[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tag36h10", tag36h10_create, tag36h10_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
};
#define NFAMILIES (sizeof families / sizeof families[0])

static const char *const family_names[] = {
    "tag36h11",         "tag25h9",       "tag16h5",        "tag36h10",       "tagStandard41h12",
    "tagStandard52h13", "tagCircle21h7", "tagCircle49h12", "tagCustom48h12", NULL};

struct poise_tag_detector {
    apriltag_detector_t *td;
    apriltag_family_t *family;
    const family_entry *entry;
    poise_tag_options opts;
    uint8_t *buf; /* the enlarged region (upsample > 1) */
    size_t cap_buf;
};

const char *const *poise_tag_family_names(void) {
    return family_names;
}

static const family_entry *find_family(const char *name) {
    for (size_t i = 0; i < NFAMILIES; i++)
        if (name && !strcmp(families[i].name, name)) return &families[i];
    return NULL;
}

void poise_tag_options_default(poise_tag_options *o) {
    memset(o, 0, sizeof *o);
    o->family = "tag36h11";
    o->decimate = 2.0;
    o->sigma = 0.0;
    o->sharpening = 0.25;
    o->refine_edges = 1;
    o->threads = 1;
    o->max_hamming = 2;
    o->min_margin = 0.0;
    o->upsample = 1;
    o->min_white_black_diff = 5;
    o->min_cluster_pixels = 5;
    o->max_line_fit_mse = 10.0;
    o->deglitch = 0;
}

static int unknown_family(const char *name, poise_error *err) {
    char list[256] = "";
    for (size_t i = 0; i < NFAMILIES; i++) {
        strncat(list, families[i].name, sizeof list - strlen(list) - 1);
        if (i + 1 < NFAMILIES) strncat(list, ", ", sizeof list - strlen(list) - 1);
    }
    return poise_error_set(err, "unknown tag family '%s' (known: %s)", name ? name : "(null)",
                           list);
}

int poise_tag_detector_create(const poise_tag_options *opts, poise_tag_detector **out,
                              poise_error *err) {
    *out = NULL;
    const family_entry *fe = find_family(opts->family);
    if (!fe) return unknown_family(opts->family, err);
    if (!(opts->decimate >= 1.0 && opts->decimate <= 16.0))
        return poise_error_set(err, "decimate %g out of range (expected 1..16)", opts->decimate);
    if (!(opts->sigma >= 0.0 && opts->sigma <= 10.0))
        return poise_error_set(err, "sigma %g out of range (expected 0..10 px)", opts->sigma);
    if (!(opts->sharpening >= 0.0 && opts->sharpening <= 10.0))
        return poise_error_set(err, "sharpening %g out of range (expected 0..10)",
                               opts->sharpening);
    if (opts->threads < 1 || opts->threads > 64)
        return poise_error_set(err, "threads %d out of range (expected 1..64)", opts->threads);
    if (opts->max_hamming < 0 || opts->max_hamming > 2)
        return poise_error_set(err, "max_hamming %d out of range (expected 0..2)",
                               opts->max_hamming);
    if (opts->upsample < 1 || opts->upsample > 4)
        return poise_error_set(err, "upsample %d out of range (expected 1..4)", opts->upsample);
    if (opts->min_white_black_diff < 0 || opts->min_white_black_diff > 255)
        return poise_error_set(err, "min_white_black_diff %d out of range (expected 0..255)",
                               opts->min_white_black_diff);
    if (opts->min_cluster_pixels < 1 || opts->min_cluster_pixels > 100000)
        return poise_error_set(err, "min_cluster_pixels %d out of range (expected 1..100000)",
                               opts->min_cluster_pixels);
    if (!(opts->max_line_fit_mse > 0.0 && opts->max_line_fit_mse <= 1000.0))
        return poise_error_set(err, "max_line_fit_mse %g out of range (expected (0, 1000] px^2)",
                               opts->max_line_fit_mse);

    poise_tag_detector *d = calloc(1, sizeof *d);
    if (!d) return poise_error_set(err, "out of memory");
    d->entry = fe;
    d->opts = *opts;
    d->opts.family = fe->name; /* static storage: the caller's string may go away */
    d->family = fe->create();
    d->td = apriltag_detector_create();
    if (!d->family || !d->td) {
        poise_tag_detector_free(d);
        return poise_error_set(err, "out of memory creating the %s detector", fe->name);
    }
    /* Decode tables only as deep as the hamming we keep: less memory, faster. */
    apriltag_detector_add_family_bits(d->td, d->family, opts->max_hamming);
    d->td->quad_decimate = (float)opts->decimate;
    d->td->quad_sigma = (float)opts->sigma;
    d->td->decode_sharpening = opts->sharpening;
    d->td->refine_edges = opts->refine_edges != 0;
    d->td->nthreads = opts->threads;
    d->td->qtp.min_white_black_diff = opts->min_white_black_diff;
    d->td->qtp.min_cluster_pixels = opts->min_cluster_pixels;
    d->td->qtp.max_line_fit_mse = (float)opts->max_line_fit_mse;
    d->td->qtp.deglitch = opts->deglitch != 0;
    *out = d;
    return 0;
}

void poise_tag_detector_free(poise_tag_detector *d) {
    if (!d) return;
    if (d->td) apriltag_detector_destroy(d->td);
    if (d->family) d->entry->destroy(d->family);
    free(d->buf);
    free(d);
}

int poise_tag_list_push(poise_tag_list *list, const poise_tag_detection *det) {
    if (list->count == list->capacity) {
        size_t cap = list->capacity ? 2 * list->capacity : 16;
        poise_tag_detection *p = realloc(list->items, cap * sizeof *p);
        if (!p) return -1;
        list->items = p, list->capacity = cap;
    }
    list->items[list->count++] = *det;
    return 0;
}

void poise_tag_list_free(poise_tag_list *list) {
    free(list->items);
    memset(list, 0, sizeof *list);
}

static int grow(void **p, size_t *cap, size_t need) {
    if (need <= *cap) return 0;
    void *q = realloc(*p, need);
    if (!q) return -1;
    *p = q, *cap = need;
    return 0;
}

/* Bilinear enlargement of a w x h grey image (stride) by `up` into d->buf: output
 * pixel i samples the source at (i + 0.5) / up - 0.5 (pixel centres), clamped. */
static int upsample_region(poise_tag_detector *d, const uint8_t *src, int stride, int w, int h,
                           int up) {
    int uw = w * up, uh = h * up;
    if (grow((void **)&d->buf, &d->cap_buf, (size_t)uw * uh)) return -1;
    for (int y = 0; y < uh; y++) {
        double sy = (y + 0.5) / up - 0.5;
        int iy = (int)floor(sy);
        float fy = (float)(sy - iy);
        int y0 = iy < 0 ? 0 : iy, y1 = iy + 1 >= h ? h - 1 : iy + 1;
        if (iy + 1 < 0) y1 = 0;
        const uint8_t *r0 = src + (size_t)y0 * stride, *r1 = src + (size_t)y1 * stride;
        uint8_t *out = d->buf + (size_t)y * uw;
        for (int x = 0; x < uw; x++) {
            double sx = (x + 0.5) / up - 0.5;
            int ix = (int)floor(sx);
            float fx = (float)(sx - ix);
            int x0 = ix < 0 ? 0 : ix, x1 = ix + 1 >= w ? w - 1 : ix + 1;
            float a = r0[x0] + fx * (r0[x1] - r0[x0]), b = r1[x0] + fx * (r1[x1] - r1[x0]);
            out[x] = (uint8_t)(a + fy * (b - a) + 0.5f);
        }
    }
    return 0;
}

int poise_tag_detect_region(poise_tag_detector *d, const poise_image *img, int x0, int y0, int w,
                            int h, poise_tag_list *list, poise_error *err) {
    if (!img || !img->data || img->width <= 0 || img->height <= 0 || img->stride < img->width)
        return poise_error_set(err, "tag detection: invalid image");
    int x1 = x0 + w, y1 = y0 + h;
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > img->width) x1 = img->width;
    if (y1 > img->height) y1 = img->height;
    /* Too small to hold a decodable tag: nothing to find. */
    if (x1 - x0 < 8 || y1 - y0 < 8) return 0;

    /* A view into the frame (image_u8_t has const fields, so initialise it), or
     * the region blurred and/or enlarged into the detector's buffers. */
    const uint8_t *src = img->data + (size_t)y0 * img->stride + x0;
    int stride = img->stride, w0 = x1 - x0, h0 = y1 - y0, up = d->opts.upsample;
    if (up > 1) {
        if (upsample_region(d, src, stride, w0, h0, up))
            return poise_error_set(err, "out of memory enlarging a %dx%d region", w0, h0);
        src = d->buf, stride = w0 * up;
    }
    image_u8_t im = {.width = w0 * up, .height = h0 * up, .stride = stride, .buf = (uint8_t *)src};
    zarray_t *dets = apriltag_detector_detect(d->td, &im);
    if (!dets) return poise_error_set(err, "tag detection failed (out of memory?)");
    int rc = 0;
    for (int i = 0; i < zarray_size(dets); i++) {
        apriltag_detection_t *a;
        zarray_get(dets, i, &a);
        if (a->hamming > d->opts.max_hamming || a->decision_margin < d->opts.min_margin) continue;
        poise_tag_detection t;
        t.id = a->id;
        t.hamming = a->hamming;
        t.margin = a->decision_margin;
        /* Library coordinates put (0,0) at a pixel's corner, so an enlarged image's
         * coordinates are the region's times `up`. */
        for (int k = 0; k < 4; k++) {
            t.corners[k][0] = a->p[k][0] / up + x0 + APRILTAG_TO_POISE;
            t.corners[k][1] = a->p[k][1] / up + y0 + APRILTAG_TO_POISE;
        }
        t.centre[0] = a->c[0] / up + x0 + APRILTAG_TO_POISE;
        t.centre[1] = a->c[1] / up + y0 + APRILTAG_TO_POISE;
        if (poise_tag_list_push(list, &t)) {
            rc = poise_error_set(err, "out of memory storing detections");
            break;
        }
    }
    apriltag_detections_destroy(dets);
    return rc;
}

int poise_tag_detect(poise_tag_detector *d, const poise_image *img, poise_tag_list *list,
                     poise_error *err) {
    if (!img) return poise_error_set(err, "tag detection: no image");
    return poise_tag_detect_region(d, img, 0, 0, img->width, img->height, list, err);
}

int poise_tag_family_size(const char *name) {
    const family_entry *fe = find_family(name);
    if (!fe) return -1;
    apriltag_family_t *f = fe->create();
    int n = f ? (int)f->ncodes : -1;
    if (f) fe->destroy(f);
    return n;
}

int poise_tag_family_cells(const char *name, int *total_cells, int *black_cells) {
    const family_entry *fe = find_family(name);
    if (!fe) return -1;
    apriltag_family_t *f = fe->create();
    if (!f) return -1;
    *total_cells = f->total_width;
    *black_cells = f->width_at_border;
    fe->destroy(f);
    return 0;
}

int poise_tag_bitmap(const char *name, int id, poise_image *out, int *black_cells,
                     poise_error *err) {
    memset(out, 0, sizeof *out);
    const family_entry *fe = find_family(name);
    if (!fe) return unknown_family(name, err);
    apriltag_family_t *f = fe->create();
    if (!f) return poise_error_set(err, "out of memory");
    int rc = 0;
    if (id < 0 || (uint32_t)id >= f->ncodes) {
        rc = poise_error_set(err, "tag id %d outside family %s (0..%u)", id, fe->name,
                             f->ncodes - 1);
    } else {
        image_u8_t *im = apriltag_to_image(f, id);
        if (!im) {
            rc = poise_error_set(err, "out of memory rendering %s id %d", fe->name, id);
        } else {
            out->width = out->stride = im->width;
            out->height = im->height;
            out->data = malloc((size_t)im->width * im->height);
            if (!out->data) {
                rc = poise_error_set(err, "out of memory");
            } else {
                for (int y = 0; y < im->height; y++)
                    memcpy(out->data + (size_t)y * im->width, im->buf + (size_t)y * im->stride,
                           im->width);
            }
            image_u8_destroy(im);
        }
        if (black_cells) *black_cells = f->width_at_border;
    }
    fe->destroy(f);
    return rc;
}
