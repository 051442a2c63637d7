/* BVH (Biovision Hierarchy) reading and writing for any rig. docs/bvh.md has the
 * long form: what the reader accepts, the unit rule, what the writer emits and why.
 *
 * Reader: any hierarchy with one ROOT, any channel count (0..6) and order per
 * joint (files mix them), position channels on any joint (full local translation,
 * replacing OFFSET), CRLF/LF/CR, tabs, blank lines, a UTF-8 BOM, keywords in any
 * case, every "Frames:"/"Frame Time:" spelling (blanks or none around the colon),
 * joint names with ':' or spaces (the rest of the ROOT/JOINT line, trimmed; a
 * trailing '{' is the block's brace). Each motion row is one line of exactly as
 * many numbers as there are channels. A header/row frame-count mismatch becomes a
 * warning in clip->warnings naming both numbers (the clip holds the complete rows
 * present); duplicate joint names are warnings too. A malformed file fails with
 * "<path>:<line>: expected ..." (or "... found ..."); nothing is returned on
 * failure (never a partial clip). Frames are numbered from 0 in messages.
 *
 * Writer: output that Blender's importer and three.js's BVHLoader read
 * identically: "{" on its own line, exactly three OFFSET values, one root, tabs.
 * Position channels are written only on the root (when it has them) and on joints
 * whose translation varies over the clip; such a joint gets all three position
 * channels (Xposition Yposition Zposition, before its rotations) and OFFSET 0 0 0,
 * because three.js adds OFFSET to position channels while Blender replaces it
 * (and reads a missing axis as 0). A constant translation is folded into OFFSET.
 * Rotation channels keep their order. Joints are written depth-first, children in
 * index order, so a clip read from a file is written in its own joint order. End
 * Sites are written as "End Site", followed by their name unless it is the
 * reader's default "<parent>_end" (Blender and three.js ignore the name; found by
 * the fuzzer: a named End Site must survive the round trip).
 * By default values are printed as the shortest text that reads back as the same
 * double, so read -> write -> read reproduces every value exactly. */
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
    /* Refuse files claiming (or holding) more frames than this; rows are stored as
     * they are read, never pre-allocated from "Frames:", so memory follows the
     * file's size. Default 10,000,000; <= 0 or above INT_MAX means INT_MAX. */
    long max_frames;
} poise_bvh_read_options;

typedef struct poise_bvh_write_options {
    /* How motion values and offsets are printed. -1 (the default; changed from 6,
     * which loses up to ~1e-6 deg per value and more than 1e-6 file units of world
     * position on long chains): the shortest of %.15g/%.16g/%.17g that reads back as
     * the same double, i.e. an exact round trip ("5.23" stays "5.23"). >= 0: that
     * many digits after the decimal point (%.*f), for smaller files. The frame time
     * is always printed exactly. */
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

/* Formats a clip as BVH text into a malloc'd buffer (*text, NUL-terminated, *len
 * bytes; caller frees). Fails (non-zero, *text NULL) when the clip cannot be
 * written faithfully: no joints, joint 0 not the only root, a parent after its
 * child, a name that would not read back (empty, control characters, surrounding
 * blanks, trailing '{'), channels outside the motion columns or repeated, more
 * than one End Site under a joint, non-finite values or frame time <= 0.
 * (Added: used by poise_bvh_write, tests and the fuzz harness.) */
int poise_bvh_format(const poise_clip *clip, const poise_bvh_write_options *opt, char **text,
                     size_t *len, poise_error *err);

/* Writes a clip as BVH (poise_bvh_format), atomically (temporary file + rename):
 * a failure never leaves a partial file at path. 0 on success; err names path. */
int poise_bvh_write(const char *path, const poise_clip *clip, const poise_bvh_write_options *opt,
                    poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
