/* poise track: AprilTag tracks from videos (one per rig camera) or stills. */
#define _POSIX_C_SOURCE 200809L /* isatty */
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "commands.h"
#include "poise/atomic_file.h"
#include "poise/rig.h"
#include "poise/track.h"

static const char track_help[] =
    "usage: poise track --rig RIG.json VIDEO... -o TRACKS.csv [options]\n"
    "       poise track --images IMG... -o TRACKS.csv [options]\n"
    "\n"
    "Detects AprilTags in every frame and writes the track file: one row per\n"
    "detection, frame,camera,tag_id,x0,y0,...,x3,y3,margin, corners in pixels in\n"
    "OpenCV's pixel-centre convention and AprilTag corner order (the file's header\n"
    "comment says so). With --rig, give one video per camera in the rig's order;\n"
    "their sizes must match the rig and their frame counts each other. With\n"
    "--images, each image is one frame of a single camera 0.\n"
    "\n"
    "options:\n"
    "  -o, --output FILE     track file to write (required; written atomically, so\n"
    "                        a failed run leaves an existing file untouched)\n"
    "  --rig RIG.json        the cameras the videos come from (poise calibrate)\n"
    "  --images              the positional arguments are still images\n"
    "  --family F            tag family (default tag36h11)\n"
    "  --decimate D          quad detection on an image shrunk D times (default 2)\n"
    "  --sigma S             Gaussian blur before quad detection, px (default 0)\n"
    "  --sharpening S        decode sharpening (default 0.25)\n"
    "  --refine-edges 0|1    snap edges to gradients at full resolution (default 1)\n"
    "  --max-hamming N       drop detections with more corrected bits (default 2;\n"
    "                        use 0 for tag16h5)\n"
    "  --upsample N          enlarge each searched region N times before detection\n"
    "                        (default 1; 2 finds small tags, docs/tracking.md)\n"
    "  --min-white-black-diff N  grey levels a threshold tile must span (default 5)\n"
    "  --min-cluster-pixels N    smallest quad outline kept, px (default 5)\n"
    "  --max-line-fit-mse E  quad edges' largest line-fit error, px^2 (default 10)\n"
    "  --deglitch 0|1        morphological clean-up of the thresholded image\n"
    "  --follow N            look for a tag the detector misses in the N frames after\n"
    "                        (and, backwards, before) it was seen by aligning its own\n"
    "                        pattern at the predicted corners (default 0 = off; 8\n"
    "                        for small, noisy or blurred tags, docs/tracking.md)\n"
    "  --follow-mismatches N cells allowed on the wrong side (default 4)\n"
    "  --follow-grey B       cells the blurred pattern shows within B of mid-grey are\n"
    "                        not counted (default 0.15)\n"
    "  --refine-corners 0|1  re-fit every detection's corners by aligning its pattern\n"
    "                        (default 0)\n"
    "  --threads N           worker threads, frames in parallel (default 2)\n"
    "  --roi 0|1             region-of-interest mode (default 1): detect only around\n"
    "                        where tags were, with a full-frame pass every\n"
    "                        --full-every frames to find new ones (docs/tracking.md)\n"
    "  --full-every N        full-frame pass period in ROI mode (default 8)\n"
    "  --roi-union N         ROI mode: every N frames one region around all the\n"
    "                        tags instead of one each, to catch tags coming into\n"
    "                        view (default 1; 0 = never)\n"
    "  --report FILE         write a JSON report (frames, detections, timing)\n"
    "  -q, --quiet           no progress on stderr\n"
    "  -h, --help            this text\n"
    "\n"
    "Progress goes to stderr when it is a terminal. Exit status 0 on success; a\n"
    "warning when no tag was found at all.\n"
    "\n"
    "example:\n"
    "  poise track --rig studio/rig.json studio/cam0.avi studio/cam1.avi -o tracks.csv\n";

typedef struct progress_state {
    int tty;
    long total;
    double t0;
} progress_state;

static void on_progress(void *ctx, long done, long total) {
    progress_state *ps = ctx;
    (void)total;
    if (!ps->tty) return;
    double dt = cli_now_s() - ps->t0;
    if (ps->total > 0)
        fprintf(stderr, "\rtrack: %ld/%ld camera-frames (%.0f%%), %.0f frames/s ", done, ps->total,
                100.0 * done / ps->total, dt > 0 ? done / dt : 0);
    else
        fprintf(stderr, "\rtrack: %ld camera-frames, %.0f frames/s ", done, dt > 0 ? done / dt : 0);
}

static int parse_flag01(const char *opt, const char *s, int *out) {
    long v;
    if (cli_parse_int(opt, s, 0, 1, &v)) return 1;
    *out = (int)v;
    return 0;
}

/* A JSON string for user text: as is when it is UTF-8 (jansson escapes it), else
 * with every non-ASCII byte shown as '?' (jansson refuses invalid UTF-8). */
static json_t *json_text(const char *s) {
    json_t *j = json_string(s);
    if (j) return j;
    char *copy = malloc(strlen(s) + 1);
    if (!copy) return NULL;
    size_t n = 0;
    for (const unsigned char *p = (const unsigned char *)s; *p; p++)
        copy[n++] = *p < 0x80 ? (char)*p : '?';
    copy[n] = '\0';
    j = json_string(copy);
    free(copy);
    return j;
}

int cmd_track(int argc, char **argv) {
    const char *out = NULL, *rig_path = NULL, *report = NULL;
    int images = 0, quiet = 0;
    poise_track_options o;
    poise_track_options_default(&o);
    const char **inputs = calloc((size_t)argc, sizeof *inputs);
    int ninputs = 0;
    if (!inputs) return cli_fail("track: out of memory");
    int rc = 0;
    for (int i = 1; i < argc && !rc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc;
        long v;
        double d;
        if (cli_is_help(a)) {
            fputs(track_help, stdout);
            free(inputs);
            return 0;
        } else if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && has) {
            out = argv[++i];
        } else if (!strcmp(a, "--rig") && has) {
            rig_path = argv[++i];
        } else if (!strcmp(a, "--images")) {
            images = 1;
        } else if (!strcmp(a, "--family") && has) {
            o.tag.family = argv[++i];
        } else if (!strcmp(a, "--decimate") && has) {
            if (!(rc = cli_parse_double(a, argv[++i], &d))) o.tag.decimate = d;
        } else if (!strcmp(a, "--sigma") && has) {
            if (!(rc = cli_parse_double(a, argv[++i], &d))) o.tag.sigma = d;
        } else if (!strcmp(a, "--sharpening") && has) {
            if (!(rc = cli_parse_double(a, argv[++i], &d))) o.tag.sharpening = d;
        } else if (!strcmp(a, "--refine-edges") && has) {
            rc = parse_flag01(a, argv[++i], &o.tag.refine_edges);
        } else if (!strcmp(a, "--max-hamming") && has) {
            if (!(rc = cli_parse_int(a, argv[++i], 0, 2, &v))) o.tag.max_hamming = (int)v;
        } else if (!strcmp(a, "--upsample") && has) {
            if (!(rc = cli_parse_int(a, argv[++i], 1, 4, &v))) o.tag.upsample = (int)v;
        } else if (!strcmp(a, "--min-white-black-diff") && has) {
            if (!(rc = cli_parse_int(a, argv[++i], 0, 255, &v)))
                o.tag.min_white_black_diff = (int)v;
        } else if (!strcmp(a, "--min-cluster-pixels") && has) {
            if (!(rc = cli_parse_int(a, argv[++i], 1, 100000, &v)))
                o.tag.min_cluster_pixels = (int)v;
        } else if (!strcmp(a, "--max-line-fit-mse") && has) {
            if (!(rc = cli_parse_double(a, argv[++i], &d))) o.tag.max_line_fit_mse = d;
        } else if (!strcmp(a, "--deglitch") && has) {
            rc = parse_flag01(a, argv[++i], &o.tag.deglitch);
        } else if (!strcmp(a, "--refine-corners") && has) {
            rc = parse_flag01(a, argv[++i], &o.refine_corners);
        } else if (!strcmp(a, "--follow") && has) {
            if (!(rc = cli_parse_int(a, argv[++i], 0, 1000, &v))) o.follow = (int)v;
        } else if (!strcmp(a, "--follow-mismatches") && has) {
            if (!(rc = cli_parse_int(a, argv[++i], 0, 256, &v)))
                o.follow_opts.max_mismatches = (int)v;
        } else if (!strcmp(a, "--follow-grey") && has) {
            if (!(rc = cli_parse_double(a, argv[++i], &d))) o.follow_opts.grey_band = d;
        } else if (!strcmp(a, "--threads") && has) {
            if (!(rc = cli_parse_int(a, argv[++i], 1, 64, &v))) o.threads = (int)v;
        } else if (!strcmp(a, "--roi") && has) {
            rc = parse_flag01(a, argv[++i], &o.roi);
        } else if (!strcmp(a, "--full-every") && has) {
            if (!(rc = cli_parse_int(a, argv[++i], 1, 100000, &v))) o.full_every = (int)v;
        } else if (!strcmp(a, "--roi-union") && has) {
            if (!(rc = cli_parse_int(a, argv[++i], 0, 100000, &v))) o.roi_union_every = (int)v;
        } else if (!strcmp(a, "--report") && has) {
            report = argv[++i];
        } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
            quiet = 1;
        } else if (a[0] == '-' && a[1]) {
            rc = cli_fail("track: unknown or incomplete option '%s' (poise track --help)", a);
        } else {
            inputs[ninputs++] = a;
        }
    }
    if (rc) goto done;
    if (!out) {
        rc = cli_fail("track: no output: give -o TRACKS.csv");
        goto done;
    }
    if (!ninputs) {
        rc = cli_fail("track: no %s given", images ? "images" : "videos");
        goto done;
    }
    if (!images && !rig_path) {
        rc = cli_fail("track: videos need --rig RIG.json (camera order and sizes); for stills "
                      "use --images");
        goto done;
    }
    const char *outputs[] = {out, report};
    if ((rc = cli_check_outputs(outputs, 2))) goto done;

    poise_error err;
    poise_rig rig = {0};
    int *ew = NULL, *eh = NULL;
    if (rig_path) {
        if (poise_rig_load(rig_path, &rig, &err)) {
            rc = cli_fail_err(&err);
            goto done;
        }
        if (!images && rig.ncameras != ninputs) {
            rc = cli_fail("track: %s has %d camera%s but %d video%s given (one per camera, in "
                          "the rig's order)",
                          rig_path, rig.ncameras, rig.ncameras == 1 ? "" : "s", ninputs,
                          ninputs == 1 ? "" : "s");
            poise_rig_free(&rig);
            goto done;
        }
        ew = calloc((size_t)rig.ncameras, sizeof *ew);
        eh = calloc((size_t)rig.ncameras, sizeof *eh);
        for (int c = 0; ew && eh && c < rig.ncameras; c++)
            ew[c] = rig.cameras[c].width, eh[c] = rig.cameras[c].height;
    }

    progress_state ps = {!quiet && isatty(2), 0, cli_now_s()};
    o.progress = on_progress, o.progress_ctx = &ps;
    poise_tracks tracks = {0};
    poise_track_stats st;
    double t0 = cli_now_s();
    int trc = images ? poise_track_images(inputs, ninputs, &o, &tracks, &st, &err)
                     : poise_track_videos(inputs, ninputs, ew, eh, &o, &tracks, &st, &err);
    double secs = cli_now_s() - t0;
    if (ps.tty) fputc('\n', stderr);
    free(ew), free(eh);
    if (trc) {
        poise_rig_free(&rig);
        rc = cli_fail_err(&err);
        goto done;
    }
    if (!images)
        for (int c = 0; c < rig.ncameras; c++)
            poise_tracks_set_camera_name(&tracks, c, rig.cameras[c].name, &err);
    poise_rig_free(&rig);
    if (poise_tracks_save(out, &tracks, &err)) {
        poise_tracks_free(&tracks);
        rc = cli_fail_err(&err);
        goto done;
    }
    if (tracks.count == 0)
        cli_warn("track: no %s tag found in %ld camera-frames (wrong --family? tags too small "
                 "for --decimate %g?)",
                 o.tag.family, st.frames, o.tag.decimate);
    printf(
        "%s: %zu detections in %ld camera-frames (%d camera%s), %.1f s, %.0f camera-frames/s%s\n",
        out, tracks.count, st.frames, tracks.ncameras, tracks.ncameras == 1 ? "" : "s", secs,
        secs > 0 ? st.frames / secs : 0, o.roi && !images ? " (ROI mode)" : "");
    if (report) {
        /* jansson escapes the output path and family (quotes, backslashes, control
         * characters) */
        json_t *j = json_object();
        json_object_set_new(j, "command", json_string("track"));
        json_object_set_new(j, "output", json_text(out));
        json_object_set_new(j, "family", json_text(o.tag.family ? o.tag.family : ""));
        json_object_set_new(j, "cameras", json_integer(tracks.ncameras));
        json_object_set_new(j, "frames", json_integer(tracks.nframes));
        json_object_set_new(j, "camera_frames", json_integer(st.frames));
        json_object_set_new(j, "detections", json_integer((json_int_t)tracks.count));
        json_object_set_new(j, "seconds", json_real(secs));
        json_object_set_new(j, "roi", json_integer(o.roi && !images));
        json_object_set_new(j, "full_passes", json_integer(st.full_passes));
        json_object_set_new(j, "roi_passes", json_integer(st.roi_passes));
        json_object_set_new(j, "roi_area", json_real(st.roi_area));
        json_object_set_new(j, "followed", json_integer(st.followed));
        char *text = json_dumps(j, JSON_INDENT(2) | JSON_REAL_PRECISION(10));
        json_decref(j);
        if (!text || poise_atomic_write(report, text, strlen(text), &err))
            rc = cli_fail("track: cannot write report %s", report);
        free(text);
    }
    poise_tracks_free(&tracks);
done:
    free(inputs);
    return rc;
}
