/* poise convert: re-export a BVH clip keeping its joint names and hierarchy, with
 * an optional change of length unit and a frame range. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "poise/bvh.h"

static const char convert_help[] =
    "usage: poise convert IN.bvh -o OUT.bvh [--unit U] [--out-unit U] [--frames A:B]\n"
    "\n"
    "Reads a BVH clip of any rig and writes it again with the same joint names,\n"
    "hierarchy and channel orders, in a form Blender, MotionBuilder, Maya, Unity\n"
    "and three.js all read the same way ('{' on its own line, three OFFSET values,\n"
    "position channels only where a joint's translation really varies). World\n"
    "positions are preserved; lengths are rescaled when the unit changes. Numbers\n"
    "are printed with as many digits as it takes to read back the same value.\n"
    "\n"
    "options:\n"
    "  -o, --output OUT.bvh  where to write (required). Written to a temporary\n"
    "                        file and renamed, so a failed run leaves an existing\n"
    "                        OUT.bvh untouched.\n"
    "  --unit U              the input's length unit instead of detecting it from\n"
    "                        the skeleton's size: m, cm, mm, in, cmu (CMU mocap,\n"
    "                        1 unit = 0.0564 m)\n"
    "  --out-unit U          the unit to write in (default: the input's unit)\n"
    "  --frames A:B          keep frames A to B, inclusive, 0-based; either end may\n"
    "                        be left open: 'A:' (A to the last), ':B' (first to B)\n"
    "  -h, --help            this text\n"
    "\n"
    "Prints one line on success: input, output, joints, the frame range kept and\n"
    "the units, e.g.\n"
    "  walk.bvh -> walk-m.bvh: 24 joints, frames 0..119 (120 of 195), 30 fps, cm -> m\n"
    "\n"
    "example:\n"
    "  poise convert 01_01.bvh -o hop.bvh --out-unit m --frames 100:339\n"
    "\n"
    "Exit status 0 on success; on failure one line 'poise: error: ...' on stderr\n"
    "and a non-zero status.\n";

typedef struct convert_args {
    const char *in, *out;
    int unit, out_unit; /* -1: detect / keep the input's */
    const char *frames; /* the --frames text, NULL when absent */
    long first, last;   /* -1: open end */
} convert_args;

static int parse_unit_opt(const char *opt, const char *v, int *out) {
    poise_unit u;
    poise_error err;
    if (poise_unit_parse(v, &u, &err)) return cli_fail("convert: %s: %s", opt, err.message);
    *out = (int)u;
    return 0;
}

static int parse_args(int argc, char **argv, convert_args *a, int *done) {
    *done = 0;
    memset(a, 0, sizeof *a);
    a->unit = a->out_unit = -1;
    a->first = a->last = -1;
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        if (cli_is_help(s)) {
            fputs(convert_help, stdout);
            *done = 1;
            return 0;
        }
        int takes_value = !strcmp(s, "-o") || !strcmp(s, "--output") || !strcmp(s, "--unit") ||
                          !strcmp(s, "--out-unit") || !strcmp(s, "--frames");
        if (takes_value) {
            if (i + 1 >= argc)
                return cli_fail("convert: %s needs a value (poise convert --help)", s);
            const char *v = argv[++i];
            if (!strcmp(s, "-o") || !strcmp(s, "--output")) {
                a->out = v;
            } else if (!strcmp(s, "--unit")) {
                if (parse_unit_opt(s, v, &a->unit)) return 1;
            } else if (!strcmp(s, "--out-unit")) {
                if (parse_unit_opt(s, v, &a->out_unit)) return 1;
            } else {
                a->frames = v;
                if (cli_parse_frame_range("convert: --frames", v, 1, 0, &a->first, &a->last))
                    return 1;
            }
        } else if (s[0] == '-' && s[1]) {
            return cli_fail("convert: unknown option '%s' (poise convert --help)", s);
        } else if (a->in) {
            return cli_fail("convert: one input at a time ('%s' and '%s' given)", a->in, s);
        } else {
            a->in = s;
        }
    }
    if (!a->in) return cli_fail("convert: missing IN.bvh (poise convert --help)");
    if (!a->out) return cli_fail("convert: missing -o OUT.bvh (poise convert --help)");
    return 0;
}

int cmd_convert(int argc, char **argv) {
    convert_args a;
    int done;
    if (parse_args(argc, argv, &a, &done)) return 1;
    if (done) return 0;

    poise_bvh_read_options ropt;
    poise_bvh_read_options_default(&ropt);
    ropt.unit = a.unit;
    poise_clip clip;
    poise_error err;
    poise_clip_init(&clip);
    if (poise_bvh_read(a.in, &ropt, &clip, &err)) return cli_fail_err(&err);

    int rc = 1;
    int total = clip.nframes;
    poise_unit in_unit = clip.unit;
    long first = a.first < 0 ? 0 : a.first;
    long last = a.last < 0 ? (long)total - 1 : a.last;
    if (a.frames) {
        if (total == 0) {
            cli_fail("convert: --frames %s: %s has no frames", a.frames, a.in);
            goto done;
        }
        if (first >= total || last >= total) {
            cli_fail("convert: --frames %s: %s has frames 0..%d", a.frames, a.in, total - 1);
            goto done;
        }
        if (first > last) {
            cli_fail("convert: --frames %s: first frame %ld is after last frame %ld", a.frames,
                     first, last);
            goto done;
        }
        if (poise_clip_trim(&clip, (int)first, (int)last, &err)) {
            cli_fail_err(&err);
            goto done;
        }
    }
    if (a.out_unit >= 0) poise_clip_set_unit(&clip, (poise_unit)a.out_unit);

    poise_bvh_write_options wopt;
    poise_bvh_write_options_default(&wopt);
    if (poise_bvh_write(a.out, &clip, &wopt, &err)) {
        cli_fail_err(&err);
        goto done;
    }
    int joints = 0;
    for (int j = 0; j < clip.njoints; j++)
        joints += !clip.joints[j].is_end_site;
    printf("%s -> %s: %d joints, ", a.in, a.out, joints);
    if (clip.nframes > 0)
        printf("frames %ld..%ld (%d of %d), ", first, last, clip.nframes, total);
    else
        printf("no frames, ");
    if (clip.frame_time > 0) printf("%.6g fps, ", 1.0 / clip.frame_time);
    printf("%s -> %s\n", poise_unit_name(in_unit), poise_unit_name(clip.unit));
    rc = 0;
done:
    poise_clip_free(&clip);
    return rc;
}
