/* BVH (Biovision Hierarchy) reading and writing for any rig.
 *
 * Reader: any hierarchy, any channel count and order per joint (files mix them),
 * position channels on any joint (full local translation, replacing OFFSET),
 * CRLF/LF, tabs, blank lines, every "Frame Time" spelling, joint names with ':' or
 * spaces. A header/row frame-count mismatch becomes a warning naming both numbers.
 * A malformed file fails with an error naming the file, the line and what was
 * expected; nothing is returned on failure (never a partial clip).
 *
 * Writer: output that Blender's importer and three.js's BVHLoader read
 * identically: "{" on its own line, exactly three OFFSET values, one root, and
 * position channels only on joints whose translation really varies over the clip
 * (or on the root). Values are printed with enough digits that a read of the
 * written file gives the same values to the printed precision. The file is
 * written to a temporary name and renamed when complete. */
#ifndef POISE_BVH_H
#define POISE_BVH_H

#include <stddef.h>

#include "poise/clip.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct poise_bvh_read_options {
    /* Unit of the file's lengths. -1 (the default) detects it from the
     * skeleton's size (poise_clip_guess_unit); a poise_unit forces it. */
    int unit;
    /* Refuse files claiming more frames than this (guards against absurd
     * "Frames:" values before allocating). Default 10,000,000. */
    long max_frames;
} poise_bvh_read_options;

typedef struct poise_bvh_write_options {
    /* Digits after the decimal point for motion values and offsets. Default 6. */
    int precision;
    /* Write position channels on every joint that has them in the clip, even when
     * constant (0, the default, drops constant non-root position channels and
     * folds their value into OFFSET). */
    int keep_all_position_channels;
} poise_bvh_write_options;

void poise_bvh_read_options_default(poise_bvh_read_options *opt);
void poise_bvh_write_options_default(poise_bvh_write_options *opt);

/* Reads a BVH file. On success fills *clip (caller frees with poise_clip_free) and
 * returns 0; on failure returns non-zero, leaves *clip empty and sets err to
 * "<path>:<line>: <what was expected>". opt may be NULL (defaults). */
int poise_bvh_read(const char *path, const poise_bvh_read_options *opt, poise_clip *clip,
                   poise_error *err);

/* Same, from memory: `name` is used in messages in place of a path. text need not
 * be NUL-terminated. Used by the reader above and by the fuzz harness. */
int poise_bvh_parse(const char *text, size_t len, const char *name,
                    const poise_bvh_read_options *opt, poise_clip *clip, poise_error *err);

/* Writes a clip as BVH, atomically (temporary file + rename). 0 on success. */
int poise_bvh_write(const char *path, const poise_clip *clip, const poise_bvh_write_options *opt,
                    poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
