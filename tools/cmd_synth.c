/* poise synth: render a synthetic capture (videos + exact ground truth) from a
 * scene file. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "commands.h"
#include "scene.h"
#include "synth.h"

static const char synth_help[] =
    "usage: poise synth SCENE.json -o DIR [--frames N] [--fps F] [--seed S] [--threads T]\n"
    "                   [--no-calibration]\n"
    "\n"
    "Renders the scene (body, motion, AprilTags, cameras: docs/synthetic-data.md)\n"
    "and writes into DIR (created if missing):\n"
    "  <camera>.avi           one MJPG video per camera\n"
    "  rig.json               the true cameras\n"
    "  layout.json            the nominal tag layout (what a user would write)\n"
    "  placements_true.json   the true tag placements (same format)\n"
    "  truth.bvh              the true motion on the canonical rig\n"
    "  truth_corners.csv      every tag in every camera and frame: track format\n"
    "                         (OpenCV pixel centres, AprilTag corner order) plus\n"
    "                         'visible' (0..1); margin = projected side, pixels\n"
    "  calib/                 calibration board sweeps per camera and floor-board\n"
    "                         stills seen by all cameras (for poise calibrate)\n"
    "Every file is written under a temporary name and renamed when complete.\n"
    "Same scene and seed give byte-identical files.\n"
    "\n"
    "options:\n"
    "  -o, --output DIR   output directory (required)\n"
    "  --frames N         frame count (default: the scene's, or its motion's length)\n"
    "  --fps F            frame rate instead of the scene's (the same motion sampled\n"
    "                     more or less often; fewer frames render faster)\n"
    "  --seed S           seed for tag placements and noise (default: the scene's)\n"
    "  --threads T        render threads (default 2)\n"
    "  --no-calibration   skip the calibration sequences\n"
    "  -h, --help         this text\n"
    "\n"
    "example:\n"
    "  poise synth data-synthetic/scenes/studio4.json -o out/studio4 --frames 60\n"
    "\n"
    "Progress goes to stderr when it is a terminal. Exit status 0 on success; on\n"
    "failure one line 'poise: error: ...' on stderr and a non-zero status.\n";

static void progress(void *ctx, const char *stage, int done, int total) {
    (void)ctx;
    fprintf(stderr, "\r%s: %d/%d   ", stage, done, total);
    if (done >= total) fputc('\n', stderr);
    fflush(stderr);
}

int cmd_synth(int argc, char **argv) {
    const char *scene_path = NULL, *out = NULL;
    double fps = 0;
    poise_synth_options opt;
    poise_synth_options_default(&opt);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (cli_is_help(a)) {
            fputs(synth_help, stdout);
            return 0;
        }
        long v;
        if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(a, "--frames") && i + 1 < argc) {
            if (cli_parse_int("--frames", argv[++i], 1, 1000000, &v)) return 1;
            opt.frames = (int)v;
        } else if (!strcmp(a, "--fps") && i + 1 < argc) {
            if (cli_parse_double("synth: --fps", argv[++i], &fps)) return 1;
            if (!(fps >= 1 && fps <= 1000)) return cli_fail("synth: --fps must be in [1, 1000]");
        } else if (!strcmp(a, "--seed") && i + 1 < argc) {
            if (cli_parse_int("--seed", argv[++i], 0, 2147483647L, &v)) return 1;
            opt.use_seed = 1, opt.seed = (uint64_t)v;
        } else if (!strcmp(a, "--threads") && i + 1 < argc) {
            if (cli_parse_int("--threads", argv[++i], 1, 16, &v)) return 1;
            opt.threads = (int)v;
        } else if (!strcmp(a, "--no-calibration")) {
            opt.calibration = 0;
        } else if (a[0] == '-' && a[1]) {
            return cli_fail("synth: unknown or incomplete option '%s' (poise synth --help)", a);
        } else if (!scene_path) {
            scene_path = a;
        } else {
            return cli_fail("synth: more than one scene file ('%s', '%s')", scene_path, a);
        }
    }
    if (!scene_path) return cli_fail("synth: no scene file given (poise synth --help)");
    if (!out) return cli_fail("synth: no output directory given (-o DIR)");
    if (isatty(STDERR_FILENO)) opt.progress = progress;
    poise_scene scene;
    poise_error err;
    if (poise_scene_load(scene_path, &scene, &err)) return cli_fail_err(&err);
    if (fps > 0) scene.fps = fps;
    poise_synth_report rep;
    int rc = poise_synth_run(&scene, out, &opt, &rep, &err);
    poise_scene_free(&scene);
    if (rc) return cli_fail_err(&err);
    printf("%s -> %s: %d cameras, %d frames, %d tags, %.1f camera-frames/s\n", scene_path, out,
           rep.cameras, rep.frames, rep.tags,
           rep.render_seconds > 0 ? rep.camera_frames / rep.render_seconds : 0.0);
    return 0;
}
