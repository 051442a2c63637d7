/* poise_tag_follow (capture/poise/tags.h): a small tag (2 px a code cell, the
 * size the hard scene's tags are) rendered by area sampling at a sub-pixel
 * position, slightly rotated, blurred and with noise sigma 4, is found from a
 * guess 3 px off with its corners within 0.25 px (AprilTag's own corners on the
 * hard scene: 0.17 px RMS); the same place is rejected for another id, a blank
 * image, and a guess at the border; the detector's upsample option finds the
 * same tag with corners mapped back to the frame. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/tags.h"

#define W 96
#define H 80

/* Tag coordinates of pixel (x, y) for a tag centred at (cx, cy), rotated by a,
 * black square `side` px: (-1, -1)..(1, 1) is the black square. */
static void to_tag(double x, double y, double cx, double cy, double a, double side, double *u,
                   double *v) {
    double dx = x - cx, dy = y - cy;
    *u = (cos(a) * dx + sin(a) * dy) / (side / 2);
    *v = (-sin(a) * dx + cos(a) * dy) / (side / 2);
}

static uint32_t lcg(uint32_t *s) {
    return *s = *s * 1664525u + 1013904223u;
}

/* Area-sampled render (8x8 samples a pixel) + 3-tap blur + Gaussian noise. */
static void render(const poise_image *bits, double cx, double cy, double a, double side,
                   double noise, poise_image *img, double corners[4][2]) {
    img->width = img->stride = W, img->height = H;
    img->data = malloc(W * H);
    float *f = malloc(sizeof(float) * W * H);
    const double L = 1.25; /* the bitmap (white ring included) spans [-L, L] */
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double acc = 0;
            for (int sy = 0; sy < 8; sy++)
                for (int sx = 0; sx < 8; sx++) {
                    double u, v;
                    to_tag(x - 0.5 + (sx + 0.5) / 8, y - 0.5 + (sy + 0.5) / 8, cx, cy, a, side, &u,
                           &v);
                    double val = 128; /* the suit around the tag */
                    if (fabs(u) < L && fabs(v) < L) {
                        int i = (int)((u + L) / (2 * L) * 10), j = (int)((v + L) / (2 * L) * 10);
                        val = bits->data[j * bits->stride + i] ? 200 : 40;
                    }
                    acc += val;
                }
            f[y * W + x] = (float)(acc / 64);
        }
    uint32_t seed = 7;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double s = 0, n = 0;
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++) {
                    int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
                    double w = (dx ? 0.5 : 1) * (dy ? 0.5 : 1);
                    s += w * f[yy * W + xx], n += w;
                }
            double g = 0; /* noise: sum of 4 uniforms, scaled to unit variance */
            for (int k = 0; k < 4; k++)
                g += (lcg(&seed) >> 8) / 16777216.0 - 0.5;
            double v = s / n + noise * g * sqrt(3.0);
            img->data[y * W + x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v + 0.5);
        }
    free(f);
    static const double tq[4][2] = {{-1, 1}, {1, 1}, {1, -1}, {-1, -1}};
    for (int k = 0; k < 4; k++) {
        double u = tq[k][0] * side / 2, v = tq[k][1] * side / 2;
        corners[k][0] = cx + cos(a) * u - sin(a) * v;
        corners[k][1] = cy + sin(a) * u + cos(a) * v;
    }
}

static double worst_error(const double a[4][2], const double b[4][2]) {
    double w = 0;
    for (int k = 0; k < 4; k++)
        w = fmax(w, hypot(a[k][0] - b[k][0], a[k][1] - b[k][1]));
    return w;
}

int main(void) {
    poise_error err;
    poise_image bits7, bits8;
    int black = 0;
    CHECK(poise_tag_bitmap("tag36h11", 7, &bits7, &black, &err) == 0, "%s", err.message);
    CHECK(poise_tag_bitmap("tag36h11", 8, &bits8, NULL, &err) == 0, "%s", err.message);
    poise_image img;
    double truth[4][2];
    render(&bits7, 47.3, 39.6, 0.12, 16.0, 4.0, &img, truth);

    poise_tag_follow_options fo;
    poise_tag_follow_options_default(&fo);
    double guess[4][2];
    for (int k = 0; k < 4; k++)
        guess[k][0] = truth[k][0] + 2.4, guess[k][1] = truth[k][1] - 1.7;
    poise_tag_detection d;
    CHECK(poise_tag_follow(&img, &bits7, black, guess, &fo, &d) == 1, "tag 7 followed");
    double e = worst_error(d.corners, truth);
    check_note("followed from 2.9 px off: worst corner %.3f px, %d mismatched cells, margin %.1f",
               e, d.hamming, d.margin);
    CHECK(e < 0.25, "corners within 0.25 px (%.3f)", e);
    CHECK(d.hamming <= fo.max_mismatches && d.margin > 10, "verified");

    /* Another id at the same place; a blank frame; the border. */
    CHECK(poise_tag_follow(&img, &bits8, black, guess, &fo, &d) == 0, "tag 8 is not there");
    poise_image blank = {.width = W, .height = H, .stride = W, .data = malloc(W * H)};
    memset(blank.data, 128, W * H);
    CHECK(poise_tag_follow(&blank, &bits7, black, guess, &fo, &d) == 0, "blank: nothing");
    double edge[4][2];
    for (int k = 0; k < 4; k++)
        edge[k][0] = truth[k][0] - 40, edge[k][1] = truth[k][1];
    CHECK(poise_tag_follow(&img, &bits7, black, edge, &fo, &d) == 0, "guess at the border");

    /* upsample 2: the detector's corners, mapped back, near the truth. */
    poise_tag_options o;
    poise_tag_options_default(&o);
    o.decimate = 1, o.upsample = 2;
    poise_tag_detector *det;
    CHECK(poise_tag_detector_create(&o, &det, &err) == 0, "%s", err.message);
    poise_tag_list l = {0};
    CHECK(poise_tag_detect(det, &img, &l, &err) == 0, "%s", err.message);
    int found = 0;
    for (size_t i = 0; i < l.count; i++)
        if (l.items[i].id == 7) {
            found = 1;
            e = worst_error(l.items[i].corners, truth);
            check_note("upsample 2: worst corner %.3f px", e);
            CHECK(e < 0.6, "upsampled detection within 0.6 px (%.3f)", e);
        }
    CHECK(found, "upsample 2 finds tag 7");
    poise_tag_detector_free(det);
    o.upsample = 5;
    CHECK(poise_tag_detector_create(&o, &det, &err) != 0 && strstr(err.message, "upsample"),
          "upsample 5 refused");
    poise_tag_list_free(&l);
    poise_image_free(&img), poise_image_free(&blank);
    poise_image_free(&bits7), poise_image_free(&bits8);
    return check_done();
}
