/* Length units of BVH files and the rule that detects them from a skeleton's size.
 *
 * BVH never declares its unit. We measure the skeleton (poise_clip_height) and
 * pick the unit that makes it the most plausible human: the implied height
 * closest to 1.7 m in log ratio. Within the plausible band 1.2-2.1 m the five
 * units do not overlap (m 1.2-2.1, CMU 21-37, inch 47-83, cm 120-210,
 * mm 1200-2100 file units), so a human of any plausible height gets the right
 * unit; docs/bvh.md explains the measure and the boundaries. */
#include "poise/clip.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const struct {
    const char *name;
    double scale_m;
} unit_table[POISE_UNIT_COUNT] = {
    [POISE_UNIT_M] = {"m", 1.0},
    [POISE_UNIT_CM] = {"cm", 0.01},
    [POISE_UNIT_MM] = {"mm", 0.001},
    [POISE_UNIT_INCH] = {"in", 0.0254},
    [POISE_UNIT_CMU] = {"cmu", 0.0254 / 0.45}, /* an inch / 0.45 (CMU FAQ) */
};

/* The height the detection rule aims at (metres). */
#define PLAUSIBLE_HEIGHT_M 1.7
/* Frames sampled for the size measure (evenly spaced, first and last included). */
#define HEIGHT_SAMPLES 33

double poise_unit_scale_m(poise_unit unit) {
    if ((int)unit < 0 || unit >= POISE_UNIT_COUNT) return 1.0;
    return unit_table[unit].scale_m;
}

const char *poise_unit_name(poise_unit unit) {
    if ((int)unit < 0 || unit >= POISE_UNIT_COUNT) return "?";
    return unit_table[unit].name;
}

int poise_unit_parse(const char *name, poise_unit *unit, poise_error *err) {
    static const struct {
        const char *alias;
        poise_unit unit;
    } aliases[] = {{"m", POISE_UNIT_M},       {"metre", POISE_UNIT_M}, {"meter", POISE_UNIT_M},
                   {"cm", POISE_UNIT_CM},     {"mm", POISE_UNIT_MM},   {"in", POISE_UNIT_INCH},
                   {"inch", POISE_UNIT_INCH}, {"cmu", POISE_UNIT_CMU}};
    for (size_t i = 0; name && i < sizeof aliases / sizeof aliases[0]; i++) {
        if (strcmp(name, aliases[i].alias) == 0) {
            *unit = aliases[i].unit;
            return 0;
        }
    }
    return poise_error_set(err, "unknown unit '%s' (expected m, cm, mm, in or cmu)",
                           name ? name : "");
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* A top joint with a single child joint is a placement dummy (Bandai's joint_Root stays
 * at the origin while the body walks away): it is not part of the body. */
static int is_placement_dummy(const poise_clip *clip, int j) {
    if (clip->joints[j].parent != -1) return 0;
    int children = 0, child = -1;
    for (int k = 0; k < clip->njoints; k++)
        if (clip->joints[k].parent == j) children++, child = k;
    return children == 1 && !clip->joints[child].is_end_site;
}

/* Largest side of the bounding box of the body's joints at one frame, file units. */
static double pose_extent(const poise_clip *clip, int frame, int skip, poise_xform *world) {
    poise_clip_world(clip, frame, world);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    int used = 0;
    for (int j = 0; j < clip->njoints; j++) {
        if (j == skip) continue;
        double p[3] = {world[j].pos.x, world[j].pos.y, world[j].pos.z};
        for (int a = 0; a < 3; a++) {
            if (p[a] < lo[a]) lo[a] = p[a];
            if (p[a] > hi[a]) hi[a] = p[a];
        }
        used++;
    }
    if (!used) return 0.0;
    double best = 0.0;
    for (int a = 0; a < 3; a++)
        if (hi[a] - lo[a] > best) best = hi[a] - lo[a];
    return best / poise_unit_scale_m(clip->unit);
}

double poise_clip_height(const poise_clip *clip) {
    if (!clip || clip->njoints <= 0) return 0.0;
    poise_xform *world = malloc(sizeof *world * (size_t)clip->njoints);
    if (!world) return 0.0;
    double samples[HEIGHT_SAMPLES];
    int n = 0, skip = -1;
    for (int j = 0; j < clip->njoints; j++)
        if (is_placement_dummy(clip, j)) skip = j;
    if (clip->nframes <= 0 || clip->nchannels <= 0 || !clip->motion) {
        samples[n++] = pose_extent(clip, -1, skip, world);
    } else {
        int count = clip->nframes < HEIGHT_SAMPLES ? clip->nframes : HEIGHT_SAMPLES;
        for (int i = 0; i < count; i++) {
            int f = count == 1 ? 0 : (int)((long long)i * (clip->nframes - 1) / (count - 1));
            samples[n++] = pose_extent(clip, f, skip, world);
        }
    }
    free(world);
    qsort(samples, (size_t)n, sizeof samples[0], cmp_double);
    double h = n % 2 ? samples[n / 2] : 0.5 * (samples[n / 2 - 1] + samples[n / 2]);
    return isfinite(h) ? h : 0.0;
}

poise_unit poise_clip_guess_unit(const poise_clip *clip) {
    double h = poise_clip_height(clip);
    if (!(h > 0.0) || !isfinite(h)) return POISE_UNIT_CM; /* no size to go by */
    poise_unit best = POISE_UNIT_CM;
    double best_dist = INFINITY;
    for (int u = 0; u < POISE_UNIT_COUNT; u++) {
        double d = fabs(log(h * unit_table[u].scale_m / PLAUSIBLE_HEIGHT_M));
        if (d < best_dist) best_dist = d, best = (poise_unit)u;
    }
    return best;
}
