/* poise eval: a canonical-rig clip against the truth (MPJPE, per-joint error,
 * joint-angle RMS, root error). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "canonical_motion.h"
#include "cli.h"
#include "commands.h"
#include "poise/bvh.h"
#include "poise/fit.h"

static const char eval_help[] =
    "usage: poise eval TRUTH.bvh TEST.bvh [--json]\n"
    "\n"
    "Compares two clips on the canonical rig (what poise synth writes as truth.bvh\n"
    "and poise fit writes), frame by frame, each on its own proportions:\n"
    "  MPJPE          mean over frames of the position error of the 19 joints and\n"
    "                 5 end sites, millimetres\n"
    "  per joint      mean position error of each point, millimetres\n"
    "  angle RMS      RMS over frames and the 18 non-root joints of the angle\n"
    "                 between the local rotations, degrees\n"
    "                 (includes twists about a segment that positions cannot see)\n"
    "  segment dir    RMS over frames and segments of the angle between the world\n"
    "                 directions of each segment (parent joint to joint or end\n"
    "                 site), degrees: twist-free\n"
    "  root           mean pelvis position error (mm), RMS orientation error (deg)\n"
    "Both clips must have the same number of frames.\n"
    "\n"
    "options:\n"
    "  --json       one JSON object: frames, mpjpe_mm, max_error_mm, angle_rms_deg,\n"
    "               segment_dir_rms_deg,\n"
    "               root_pos_mm, root_angle_deg, per_frame_mm (array: each\n"
    "               frame's mean point error), per_joint_mm (object by joint or\n"
    "               end-site name), per_joint_angle_deg (object by joint name)\n"
    "  -h, --help   this text\n"
    "\n"
    "example:\n"
    "  poise eval scene/truth.bvh fitted.bvh --json\n"
    "\n"
    "Exit status 0 on success; on failure one line 'poise: error: ...' on stderr.\n";

typedef struct canon {
    poise_body body;
    poise_pose *poses;
    int n;
    double frame_time;
} canon;

static int load_canonical(const char *path, canon *c, poise_error *err) {
    poise_clip clip;
    memset(c, 0, sizeof *c);
    if (poise_bvh_read(path, NULL, &clip, err)) return -1;
    int rc = -1;
    c->n = clip.nframes;
    c->frame_time = clip.frame_time;
    c->poses = malloc(sizeof *c->poses * (size_t)(clip.nframes > 0 ? clip.nframes : 1));
    if (!c->poses) {
        poise_error_set(err, "%s: out of memory", path);
    } else if (poise_canonical_body_from_clip(&clip, &c->body, err) ||
               poise_canonical_poses_from_clip(&clip, c->poses, err)) {
        poise_error_prefix(err, "%s", path);
    } else {
        rc = 0;
    }
    poise_clip_free(&clip);
    if (rc) free(c->poses), c->poses = NULL;
    return rc;
}

/* The frames with the largest errors, worst first: up to 5 of those above 2x
 * MPJPE, so a user sees where the fit went wrong. */
static void print_worst_frames(const poise_eval_result *r, const double *frame_mm) {
    int worst[5], nw = 0;
    for (int f = 0; f < r->nframes; f++) {
        if (!(frame_mm[f] > 2 * r->mpjpe_mm)) continue;
        if (nw == 5 && frame_mm[worst[4]] >= frame_mm[f]) continue;
        int at = nw < 5 ? nw++ : 4; /* insert, then bubble up to its rank */
        worst[at] = f;
        for (; at > 0 && frame_mm[worst[at - 1]] < frame_mm[worst[at]]; at--) {
            int t = worst[at];
            worst[at] = worst[at - 1], worst[at - 1] = t;
        }
    }
    if (!nw) return;
    printf("worst frames   ");
    for (int i = 0; i < nw; i++)
        printf(" %d (%.1f mm)", worst[i], frame_mm[worst[i]]);
    printf("\n");
}

static void print_text(const poise_eval_result *r, const double *frame_mm) {
    printf("frames          %d\n", r->nframes);
    printf("MPJPE           %.3f mm (max %.3f mm)\n", r->mpjpe_mm, r->max_error_mm);
    printf("joint angle RMS %.3f deg (local rotations, twists included)\n", r->angle_rms_deg);
    printf("segment dir RMS %.3f deg (world segment directions, twist-free)\n",
           r->segment_dir_rms_deg);
    printf("root            %.3f mm, %.3f deg\n", r->root_pos_mm, r->root_angle_deg);
    print_worst_frames(r, frame_mm);
    printf("per joint (mm):\n");
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++)
        printf("  %-11s %8.3f\n", poise_rigmap_target_name(t), r->point_mm[t]);
}

static int print_json(const poise_eval_result *r, const double *frame_mm) {
    json_t *o = json_object();
    json_object_set_new(o, "frames", json_integer(r->nframes));
    json_object_set_new(o, "mpjpe_mm", json_real(r->mpjpe_mm));
    json_object_set_new(o, "max_error_mm", json_real(r->max_error_mm));
    json_object_set_new(o, "angle_rms_deg", json_real(r->angle_rms_deg));
    json_object_set_new(o, "segment_dir_rms_deg", json_real(r->segment_dir_rms_deg));
    json_object_set_new(o, "root_pos_mm", json_real(r->root_pos_mm));
    json_object_set_new(o, "root_angle_deg", json_real(r->root_angle_deg));
    json_t *pj = json_object(), *pa = json_object();
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++)
        json_object_set_new(pj, poise_rigmap_target_name(t), json_real(r->point_mm[t]));
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        json_object_set_new(pa, poise_joint_name(j), json_real(r->joint_angle_deg[j]));
    json_object_set_new(o, "per_joint_mm", pj);
    json_object_set_new(o, "per_joint_angle_deg", pa);
    json_t *pf = json_array();
    for (int f = 0; f < r->nframes; f++)
        json_array_append_new(pf, json_real(frame_mm[f]));
    json_object_set_new(o, "per_frame_mm", pf);
    char *text = json_dumps(o, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(10));
    json_decref(o);
    if (!text) return cli_fail("eval: out of memory");
    puts(text);
    free(text);
    return 0;
}

int cmd_eval(int argc, char **argv) {
    const char *paths[2] = {NULL, NULL};
    int json = 0, np = 0;
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            fputs(eval_help, stdout);
            return 0;
        } else if (!strcmp(argv[i], "--json")) {
            json = 1;
        } else if (argv[i][0] == '-' && argv[i][1]) {
            return cli_fail("eval: unknown option '%s' (poise eval --help)", argv[i]);
        } else if (np < 2) {
            paths[np++] = argv[i];
        } else {
            return cli_fail("eval: expected two clips, TRUTH.bvh and TEST.bvh; '%s' is a third",
                            argv[i]);
        }
    }
    if (np < 2) return cli_fail("eval: expected TRUTH.bvh and TEST.bvh (poise eval --help)");
    canon truth, test;
    poise_error err;
    if (load_canonical(paths[0], &truth, &err)) return cli_fail_err(&err);
    if (load_canonical(paths[1], &test, &err)) {
        free(truth.poses);
        return cli_fail_err(&err);
    }
    int rc;
    poise_eval_result r;
    double *frame_mm = malloc(sizeof *frame_mm * (size_t)(truth.n > 0 ? truth.n : 1));
    if (!frame_mm) {
        rc = cli_fail("eval: out of memory");
    } else if (truth.n != test.n) {
        rc = cli_fail("eval: %s has %d frames but %s has %d: the clips must match frame for frame",
                      paths[0], truth.n, paths[1], test.n);
    } else if (poise_eval_poses(&truth.body, truth.poses, &test.body, test.poses, truth.n, &r,
                                frame_mm, &err)) {
        rc = cli_fail_err(&err);
    } else {
        if (json)
            rc = print_json(&r, frame_mm);
        else
            print_text(&r, frame_mm), rc = 0;
    }
    free(frame_mm);
    free(truth.poses);
    free(test.poses);
    return rc;
}
