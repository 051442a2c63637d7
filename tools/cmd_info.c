/* poise info: what a BVH clip holds (joints, channels, frames, rate, unit, height)
 * and how its rig maps onto the canonical body. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "cli.h"
#include "commands.h"
#include "poise/bvh.h"
#include "poise/rigmap.h"

static const char info_help[] =
    "usage: poise info CLIP.bvh [--json] [--unit U] [--map MAP.json]\n"
    "\n"
    "Reads a BVH clip of any rig and reports what it holds and how it maps onto\n"
    "the canonical body: joints (and End Sites), channels, frames, frame rate,\n"
    "duration, the length unit (detected from the skeleton's size unless --unit\n"
    "is given), the performer's standing height in metres, the rig-map preset\n"
    "that recognised the skeleton (or \"heuristic\" when none did), the canonical\n"
    "joints and end sites left unmapped, the full map, and warnings from the\n"
    "reader.\n"
    "\n"
    "options:\n"
    "  --json          print one JSON object instead of text: joints, end_sites,\n"
    "                  channels, frames, frame_time, fps, duration_s, unit,\n"
    "                  unit_scale_m (metres per file unit), unit_detected,\n"
    "                  height_m, height_source, preset (null when no preset\n"
    "                  matched), map_method, map_file, unmapped (canonical joints),\n"
    "                  unmapped_end_sites, map (canonical -> source name or null),\n"
    "                  warnings\n"
    "  --unit U        the file's length unit instead of detecting it:\n"
    "                  m, cm, mm, in, cmu (CMU mocap, 1 unit = 0.0564 m)\n"
    "  --map MAP.json  rig-map file overriding the automatic map (schema in\n"
    "                  docs/rig-maps.md)\n"
    "  -h, --help      this text\n"
    "\n"
    "Height: the largest head-top-to-feet vertical extent over the clip's frames\n"
    "(and an upright rest pose), plus the crown when the rig stops at the head\n"
    "joint; from leg bone lengths when no frame stands upright.\n"
    "\n"
    "example:\n"
    "  poise info walk.bvh\n"
    "  poise info walk.bvh --json --unit cm --map my-rig.json\n"
    "\n"
    "Exit status 0 on success; on failure one line 'poise: error: ...' on stderr\n"
    "and a non-zero status.\n";

typedef struct info_args {
    const char *path;
    const char *map_path;
    int json;
    int unit; /* -1: detect */
} info_args;

static int parse_args(int argc, char **argv, info_args *a, int *done) {
    *done = 0;
    a->path = a->map_path = NULL;
    a->json = 0;
    a->unit = -1;
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        if (cli_is_help(s)) {
            fputs(info_help, stdout);
            *done = 1;
            return 0;
        } else if (!strcmp(s, "--json")) {
            a->json = 1;
        } else if (!strcmp(s, "--unit") || !strcmp(s, "--map")) {
            if (i + 1 >= argc) return cli_fail("info: %s needs a value (poise info --help)", s);
            const char *v = argv[++i];
            if (!strcmp(s, "--map")) {
                a->map_path = v;
            } else {
                poise_unit u;
                poise_error err;
                if (poise_unit_parse(v, &u, &err)) return cli_fail("info: --unit: %s", err.message);
                a->unit = (int)u;
            }
        } else if (s[0] == '-' && s[1]) {
            return cli_fail("info: unknown option '%s' (poise info --help)", s);
        } else if (a->path) {
            return cli_fail("info: one clip at a time ('%s' and '%s' given)", a->path, s);
        } else {
            a->path = s;
        }
    }
    if (!a->path) return cli_fail("info: missing CLIP.bvh (poise info --help)");
    return 0;
}

typedef struct info_facts {
    int joints, end_sites;
    double height_m;
    const char *height_source;
    poise_rigmap_height h;
} info_facts;

static void count_joints(const poise_clip *clip, info_facts *f) {
    f->joints = f->end_sites = 0;
    for (int j = 0; j < clip->njoints; j++) {
        if (clip->joints[j].is_end_site)
            f->end_sites++;
        else
            f->joints++;
    }
}

static void find_height(const poise_clip *clip, const poise_rigmap *map, info_facts *f) {
    poise_error err;
    if (!poise_rigmap_height_m(clip, map, &f->h, &err)) {
        f->height_m = f->h.height_m;
        f->height_source = f->h.source;
    } else {
        /* No usable map: the skeleton's extent, as unit detection measures it. */
        f->height_m = poise_clip_height(clip) * poise_unit_scale_m(clip->unit);
        f->height_source = "extent";
    }
}

static const char *src_name(const poise_clip *clip, const poise_rigmap *map, int t) {
    int s = map->source[t];
    return s >= 0 ? clip->joints[s].name : NULL;
}

static int print_json(const info_args *a, const poise_clip *clip, const poise_rigmap *map,
                      const info_facts *f) {
    double duration = clip->nframes * clip->frame_time;
    json_t *o = json_object();
    json_object_set_new(o, "file", json_string(a->path));
    json_object_set_new(o, "joints", json_integer(f->joints));
    json_object_set_new(o, "end_sites", json_integer(f->end_sites));
    json_object_set_new(o, "channels", json_integer(clip->nchannels));
    json_object_set_new(o, "frames", json_integer(clip->nframes));
    json_object_set_new(o, "frame_time", json_real(clip->frame_time));
    json_object_set_new(o, "fps",
                        clip->frame_time > 0 ? json_real(1.0 / clip->frame_time) : json_null());
    json_object_set_new(o, "duration_s", json_real(duration));
    json_object_set_new(o, "unit", json_string(poise_unit_name(clip->unit)));
    json_object_set_new(o, "unit_scale_m", json_real(poise_unit_scale_m(clip->unit)));
    json_object_set_new(o, "unit_detected", json_boolean(clip->unit_detected));
    json_object_set_new(o, "height_m",
                        isfinite(f->height_m) ? json_real(f->height_m) : json_null());
    json_object_set_new(o, "height_source", json_string(f->height_source));
    json_object_set_new(o, "preset", map->is_preset ? json_string(map->method) : json_null());
    json_object_set_new(o, "map_method", json_string(map->method));
    json_object_set_new(o, "map_file", a->map_path ? json_string(a->map_path) : json_null());
    json_t *unmapped = json_array(), *unmapped_end = json_array(), *m = json_object();
    int idx[POISE_RIGMAP_TARGET_COUNT];
    int n = poise_rigmap_unmapped_joints(map, idx);
    for (int i = 0; i < n; i++)
        json_array_append_new(unmapped, json_string(poise_joint_name(idx[i])));
    n = poise_rigmap_unmapped_end_sites(map, idx);
    for (int i = 0; i < n; i++)
        json_array_append_new(unmapped_end, json_string(poise_end_site_name(idx[i])));
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++) {
        const char *s = src_name(clip, map, t);
        json_object_set_new(m, poise_rigmap_target_name(t), s ? json_string(s) : json_null());
    }
    json_object_set_new(o, "unmapped", unmapped);
    json_object_set_new(o, "unmapped_end_sites", unmapped_end);
    json_object_set_new(o, "map", m);
    json_t *w = json_array();
    for (int i = 0; i < clip->nwarnings; i++)
        json_array_append_new(w, json_string(clip->warnings[i]));
    json_object_set_new(o, "warnings", w);
    char *text = json_dumps(o, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(10));
    json_decref(o);
    if (!text) return cli_fail("info: out of memory");
    puts(text);
    free(text);
    return 0;
}

static void print_names(const char *label, const int *idx, int n, const char *(*name)(int)) {
    printf("%-10s %s", label, *label ? "" : "end sites: ");
    if (!n) printf("none");
    for (int i = 0; i < n; i++)
        printf("%s%s", i ? ", " : "", name(idx[i]));
    putchar('\n');
}

static void print_text(const info_args *a, const poise_clip *clip, const poise_rigmap *map,
                       const info_facts *f) {
    printf("%-10s %s\n", "file", a->path);
    printf("%-10s %d (+ %d End Sites)\n", "joints", f->joints, f->end_sites);
    printf("%-10s %d\n", "channels", clip->nchannels);
    printf("%-10s %d\n", "frames", clip->nframes);
    if (clip->frame_time > 0)
        printf("%-10s %.3f (frame time %.7g s)\n", "fps", 1.0 / clip->frame_time, clip->frame_time);
    printf("%-10s %.3f s\n", "duration", clip->nframes * clip->frame_time);
    printf("%-10s %s (%.7g m per unit, %s)\n", "unit", poise_unit_name(clip->unit),
           poise_unit_scale_m(clip->unit), clip->unit_detected ? "detected" : "given");
    if (isfinite(f->height_m))
        printf("%-10s %.3f m (%s)\n", "height", f->height_m, f->height_source);
    else
        printf("%-10s unknown\n", "height");
    if (map->is_preset)
        printf("%-10s preset %s%s\n", "rig map", map->method, map->overrides ? " + map file" : "");
    else
        printf("%-10s %s (no preset matched)%s\n", "rig map", map->method,
               map->overrides ? " + map file" : "");
    int idx[POISE_RIGMAP_TARGET_COUNT];
    int n = poise_rigmap_unmapped_joints(map, idx);
    print_names("unmapped", idx, n, poise_joint_name);
    n = poise_rigmap_unmapped_end_sites(map, idx);
    print_names("", idx, n, poise_end_site_name);
    printf("map:\n");
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++) {
        const char *s = src_name(clip, map, t);
        printf("  %-10s <- %s\n", poise_rigmap_target_name(t), s ? s : "(none)");
    }
    for (int i = 0; i < clip->nwarnings; i++)
        printf("warning: %s\n", clip->warnings[i]);
}

int cmd_info(int argc, char **argv) {
    info_args a;
    int done;
    if (parse_args(argc, argv, &a, &done)) return 1;
    if (done) return 0;

    poise_bvh_read_options opt;
    poise_bvh_read_options_default(&opt);
    opt.unit = a.unit;
    poise_clip clip;
    poise_error err;
    poise_clip_init(&clip);
    if (poise_bvh_read(a.path, &opt, &clip, &err)) return cli_fail_err(&err);

    poise_rigmap map;
    int rc = 0;
    if (a.map_path) {
        rc = poise_rigmap_load(a.map_path, &clip, &map, &err);
    } else {
        poise_rigmap_guess(&clip, &map);
    }
    if (rc) {
        poise_clip_free(&clip);
        return cli_fail_err(&err);
    }
    info_facts f;
    count_joints(&clip, &f);
    find_height(&clip, &map, &f);
    if (a.json)
        rc = print_json(&a, &clip, &map, &f);
    else
        print_text(&a, &clip, &map, &f);
    poise_clip_free(&clip);
    return rc;
}
