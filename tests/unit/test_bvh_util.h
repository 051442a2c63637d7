/* Helpers shared by the BVH tests (header-only; each test is one program). */
#ifndef POISE_TEST_BVH_UTIL_H
#define POISE_TEST_BVH_UTIL_H

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "poise/bvh.h"

/* Reads `text` as BVH with the unit forced (so two clips compare in one unit). */
static inline int tb_parse(const char *text, size_t len, const char *name, int unit,
                           poise_clip *clip, poise_error *err) {
    poise_bvh_read_options ro;
    poise_bvh_read_options_default(&ro);
    ro.unit = unit;
    return poise_bvh_parse(text, len, name, &ro, clip, err);
}

/* read -> format -> parse, keeping the unit. */
static inline int tb_roundtrip(const poise_clip *in, const poise_bvh_write_options *wo,
                               poise_clip *out, poise_error *err) {
    char *text;
    size_t len;
    poise_clip_init(out);
    if (poise_bvh_format(in, wo, &text, &len, err)) return -1;
    int rc = tb_parse(text, len, "<roundtrip>", (int)in->unit, out, err);
    free(text);
    return rc;
}

/* Largest distance between the two clips' world joint positions over all frames,
 * in a's file units. The clips must have the same joints in the same order. */
static inline double tb_max_world_error(const poise_clip *a, const poise_clip *b) {
    if (a->njoints != b->njoints || a->nframes != b->nframes) return INFINITY;
    poise_xform *wa = malloc(sizeof *wa * (size_t)a->njoints);
    poise_xform *wb = malloc(sizeof *wb * (size_t)b->njoints);
    double worst = 0, scale = poise_unit_scale_m(a->unit);
    for (int f = 0; f < a->nframes; f++) {
        poise_clip_world(a, f, wa);
        poise_clip_world(b, f, wb);
        for (int j = 0; j < a->njoints; j++) {
            double d = poise_v3_dist(wa[j].pos, wb[j].pos) / scale;
            if (!(d <= worst)) worst = d; /* NaN propagates as failure */
        }
    }
    free(wa);
    free(wb);
    return worst;
}

/* Rotation channels of a joint in order, as a string such as "ZXY" ("" for none). */
static inline void tb_rotation_order(const poise_clip_joint *jt, char out[8]) {
    int k = 0;
    for (int c = 0; c < jt->nchannels; c++)
        if (jt->channels[c] >= POISE_CH_XROT)
            out[k++] = (char)('X' + (jt->channels[c] - POISE_CH_XROT));
    out[k] = '\0';
}

/* Same joints (names, parents, End Sites), same rotation channel orders, same
 * frame count and timing. On mismatch writes the reason into why. */
static inline int tb_same_hierarchy(const poise_clip *a, const poise_clip *b, char *why, size_t n) {
    if (a->njoints != b->njoints)
        return snprintf(why, n, "%d vs %d joints", a->njoints, b->njoints), 0;
    if (a->nframes != b->nframes)
        return snprintf(why, n, "%d vs %d frames", a->nframes, b->nframes), 0;
    if (a->frame_time != b->frame_time)
        return snprintf(why, n, "frame time %.17g vs %.17g", a->frame_time, b->frame_time), 0;
    for (int j = 0; j < a->njoints; j++) {
        const poise_clip_joint *x = &a->joints[j], *y = &b->joints[j];
        char ox[8], oy[8];
        tb_rotation_order(x, ox);
        tb_rotation_order(y, oy);
        if (strcmp(x->name, y->name) || x->parent != y->parent ||
            x->is_end_site != y->is_end_site || strcmp(ox, oy))
            return snprintf(why, n, "joint %d: '%s' parent %d end %d order %s vs '%s' %d %d %s", j,
                            x->name, x->parent, x->is_end_site, ox, y->name, y->parent,
                            y->is_end_site, oy),
                   0;
    }
    return 1;
}

/* Collects every *.bvh under dir (recursively), sorted. Returns the count. */
static inline int tb_cmp_str(const void *a, const void *b) {
    return strcmp(*(char *const *)a, *(char *const *)b);
}
static inline void tb_walk(const char *dir, char ***paths, int *n) {
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.') continue;
        size_t len = strlen(dir) + strlen(e->d_name) + 2;
        char *p = malloc(len);
        snprintf(p, len, "%s/%s", dir, e->d_name);
        struct stat st;
        if (stat(p, &st) == 0 && S_ISDIR(st.st_mode)) {
            tb_walk(p, paths, n);
            free(p);
        } else if (strlen(e->d_name) > 4 &&
                   strcmp(e->d_name + strlen(e->d_name) - 4, ".bvh") == 0) {
            *paths = realloc(*paths, sizeof **paths * (size_t)(*n + 1));
            (*paths)[(*n)++] = p;
        } else {
            free(p);
        }
    }
    closedir(d);
}
static inline int tb_find_bvh(const char *dir, char ***paths) {
    int n = 0;
    *paths = NULL;
    tb_walk(dir, paths, &n);
    if (n > 1) qsort(*paths, (size_t)n, sizeof **paths, tb_cmp_str);
    return n;
}

#endif
