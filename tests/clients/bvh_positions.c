/* Test helper for the client tests (tests/clients/threejs.sh, blender.sh): reads a BVH file with
 * our reader, writes it again with our writer, and prints our own forward
 * kinematics (poise_clip_world) of the clip as read, at evenly spaced frames, as
 * one JSON object on stdout. The client scripts load the written file with a real
 * third-party reader (three.js, Blender) and compare their world joint positions
 * to these.
 *
 *   bvh_positions IN.bvh OUT.bvh [--samples N] [--unit U]
 *
 * Output:
 *   {"source": IN, "written": OUT, "unit": "cm", "unit_scale_m": 0.01,
 *    "frame_time": 0.0333, "nframes": 120, "frames": [0, 23, ...],
 *    "joints": [{"name": "Hips", "parent": -1, "end_site": false,
 *                "offset": [x, y, z]}, ...],
 *    "positions": [[[x, y, z] per joint] per sampled frame]}
 * joints are in file order with end sites included (the order three.js's
 * BVHLoader gives its bones); positions are world positions in metres, Y up, as
 * poise_clip_world gives them; offset is the joint's OFFSET in file units. Exit 0 on success, 1
 * with a message on stderr. */
#include <jansson.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/bvh.h"
#include "poise/clip.h"

static int usage(void) {
    fprintf(stderr, "usage: bvh_positions IN.bvh OUT.bvh [--samples N] [--unit U]\n");
    return 1;
}

static json_t *joint_list(const poise_clip *clip) {
    json_t *list = json_array();
    for (int j = 0; j < clip->njoints; j++) {
        const poise_clip_joint *jt = &clip->joints[j];
        json_array_append_new(list,
                              json_pack("{s:s, s:i, s:b, s:[f, f, f]}", "name", jt->name, "parent",
                                        jt->parent, "end_site", jt->is_end_site, "offset",
                                        jt->offset[0], jt->offset[1], jt->offset[2]));
    }
    return list;
}

/* World positions of every joint at each sampled frame (metres). */
static json_t *positions_at(const poise_clip *clip, json_t *frames) {
    poise_xform *world = malloc(sizeof *world * (size_t)clip->njoints);
    json_t *out = json_array();
    size_t i;
    json_t *f;
    json_array_foreach(frames, i, f) {
        poise_clip_world(clip, (int)json_integer_value(f), world);
        json_t *row = json_array();
        for (int j = 0; j < clip->njoints; j++)
            json_array_append_new(
                row, json_pack("[f, f, f]", world[j].pos.x, world[j].pos.y, world[j].pos.z));
        json_array_append_new(out, row);
    }
    free(world);
    return out;
}

int main(int argc, char **argv) {
    if (argc < 3) return usage();
    const char *in = argv[1], *out = argv[2];
    int samples = 5;
    poise_bvh_read_options ropt;
    poise_bvh_read_options_default(&ropt);
    poise_error err;
    for (int a = 3; a < argc; a++) {
        if (!strcmp(argv[a], "--samples") && a + 1 < argc) {
            samples = atoi(argv[++a]);
            if (samples < 1) return usage();
        } else if (!strcmp(argv[a], "--unit") && a + 1 < argc) {
            poise_unit u;
            if (poise_unit_parse(argv[++a], &u, &err)) {
                fprintf(stderr, "bvh_positions: %s\n", err.message);
                return 1;
            }
            ropt.unit = (int)u;
        } else {
            return usage();
        }
    }

    poise_clip clip;
    if (poise_bvh_read(in, &ropt, &clip, &err)) {
        fprintf(stderr, "bvh_positions: %s\n", err.message);
        return 1;
    }
    poise_bvh_write_options wopt;
    poise_bvh_write_options_default(&wopt);
    if (poise_bvh_write(out, &clip, &wopt, &err)) {
        fprintf(stderr, "bvh_positions: %s\n", err.message);
        poise_clip_free(&clip);
        return 1;
    }

    /* Evenly spaced frames, first and last included, no repeats. */
    json_t *frames = json_array();
    int n = clip.nframes < samples ? clip.nframes : samples;
    for (int k = 0; k < n; k++) {
        int f = n == 1 ? 0 : (int)((long)k * (clip.nframes - 1) / (n - 1));
        json_array_append_new(frames, json_integer(f));
    }

    json_t *doc =
        json_pack("{s:s, s:s, s:s, s:f, s:f, s:i}", "source", in, "written", out, "unit",
                  poise_unit_name(clip.unit), "unit_scale_m", poise_unit_scale_m(clip.unit),
                  "frame_time", clip.frame_time, "nframes", clip.nframes);
    json_object_set_new(doc, "joints", joint_list(&clip));
    json_object_set_new(doc, "positions", positions_at(&clip, frames));
    json_object_set_new(doc, "frames", frames);
    int rc = json_dumpf(doc, stdout, JSON_COMPACT | JSON_REAL_PRECISION(17));
    fputc('\n', stdout);
    json_decref(doc);
    poise_clip_free(&clip);
    return rc ? 1 : 0;
}
