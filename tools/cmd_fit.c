/* poise fit: the canonical body fitted to a recorded clip of any rig
 * (--clip) or to AprilTag tracks (--tracks). */
#define _POSIX_C_SOURCE 200809L /* isatty */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <jansson.h>

#include "canonical_motion.h"
#include "cli.h"
#include "layout.h"
#include "poise/rig.h"
#include "poise/tracks.h"
#include "commands.h"
#include "poise/atomic_file.h"
#include "poise/bvh.h"
#include "poise/fit.h"

static const char fit_help[] =
    "usage: poise fit --clip SOURCE.bvh [--map PRESET|MAP.json] -o CANONICAL.bvh\n"
    "                 [--report R.json] [--unit U] [--threads N] [--no-offsets]\n"
    "       poise fit --tracks TRACKS.csv --rig RIG.json --layout LAYOUT.json\n"
    "                 -o CLIP.bvh [--report R.json] [--fps F] [--neutral A:B]\n"
    "                 [--calibration-frames N] [--smoothness W] [--frame-by-frame]\n"
    "                 [--save-subject SUBJECT.json]\n"
    "       poise fit --tracks TRACKS.csv --rig RIG.json --subject SUBJECT.json\n"
    "                 -o CLIP.bvh [--report R.json] [--fps F] [--smoothness W]\n"
    "\n"
    "Fits the canonical body (docs/canonical-body.md) with Ceres and writes it as a\n"
    "canonical-rig BVH with the input's frame count and frame time.\n"
    "\n"
    "--clip: every source joint and end site the rig map assigns to a canonical\n"
    "one is a 3-D marker. Proportions come from the source (bone lengths: median\n"
    "distance of the mapped joints over frames); each marker's offset from our\n"
    "joint is calibrated on a spread of frames (source joint centres do not sit\n"
    "where ours do); then every frame is solved, warm-started from the previous\n"
    "one, within the joint limits. The report gives the position error of every\n"
    "mapped joint. docs/fitting.md has the details.\n"
    "\n"
    "--tracks: see docs/fitting.md: tag corners from every camera, subject\n"
    "calibration (proportions, tag placements), tracking with a robust loss and\n"
    "smoothness; frames with too few observations are bridged and flagged (a\n"
    "gap no camera saw by minimum jerk from the motion on both sides; on\n"
    "studio4's range of motion ~5 mm off in gaps of 1/3 s, ~5 cm in gaps of 1 s).\n"
    "A capture session calibrates once: --save-subject keeps the performer's\n"
    "calibrated proportions and tag placements, and --subject tracks later takes\n"
    "with them, without calibration (about 6x faster; a take with occlusions\n"
    "then need not calibrate from its own gaps).\n"
    "\n"
    "options:\n"
    "  --clip SOURCE.bvh     a recorded clip, any rig\n"
    "  --map PRESET|FILE     rig map: a preset name (bandai, cmu-motionbuilder,\n"
    "                        cmu-3dsmax, mixamo, biovision) or a map file\n"
    "                        (docs/rig-maps.md). Default: the canonical rig's own\n"
    "                        names, else the first preset that matches, else the\n"
    "                        name heuristic (as poise info shows)\n"
    "  --unit U              the source's length unit (m, cm, mm, in, cmu) instead\n"
    "                        of detecting it\n"
    "  --no-offsets          markers sit exactly on our joints (no calibration)\n"
    "  --tracks TRACKS.csv   tag detections (poise track)\n"
    "  --rig RIG.json        the cameras (poise calibrate)\n"
    "  --layout LAYOUT.json  nominal tag layout: tag id -> segment, size, placement.\n"
    "                        A subject file (--save-subject) works too: the\n"
    "                        calibration then starts from its proportions and\n"
    "                        placements (re-calibrating a performer on a new take)\n"
    "  --subject FILE        a subject saved by --save-subject (instead of\n"
    "                        --layout): its tags, placements and proportions are\n"
    "                        used as they are; no calibration, so --neutral,\n"
    "                        --calibration-frames, --no-placements and\n"
    "                        --no-proportions do not apply\n"
    "  --save-subject FILE   write the fitted subject: the layout with the\n"
    "                        calibrated placements plus \"body\" (height and bone\n"
    "                        lengths); written atomically\n"
    "  --no-placements       keep the layout's nominal tag placements\n"
    "  --no-proportions      keep the height-scaled default bone lengths (a\n"
    "                        subject given as --layout: its lengths)\n"
    "  --calibration-frames N  frames of the first subject calibration, the most\n"
    "                        varied poses of the clip (default 120); the last pass,\n"
    "                        started near the answer, uses 3N. Time grows about\n"
    "                        linearly\n"
    "  --smoothness W        weight of the second-difference prior: pixels of\n"
    "                        residual per metre (or radian) of x[f-1] - 2 x[f] +\n"
    "                        x[f+1] at 30 frames/s, times (fps/30)^2 at other\n"
    "                        rates (default 5; 0: none)\n"
    "  --frame-by-frame      skip the clip smoother: keep the frame-by-frame\n"
    "                        tracking (each frame smoothed against the ones\n"
    "                        before it only; gaps interpolated linearly)\n"
    "  --neutral A:B         frames A..B (0-based, inclusive) show the static\n"
    "                        trial: the performer stands still in the neutral\n"
    "                        pose (back and neck straight, shoulders relaxed,\n"
    "                        head level and forward, hands in line with the\n"
    "                        forearms, feet flat). It fixes how the hands, head,\n"
    "                        feet and spine sit against their tags, which no\n"
    "                        motion shows; without it the nominal layout decides. A\n"
    "                        single frame: --neutral A\n"
    "  --fps F               frame rate of the tracked videos: the output's frame\n"
    "                        time and the smoothness' time scale (default: the\n"
    "                        tracks file's '# fps:', which poise track writes from\n"
    "                        the videos; else 30)\n"
    "  -o, --output FILE     the fitted clip (canonical rig; written atomically)\n"
    "  --report R.json       machine-readable report (written atomically). --clip:\n"
    "                        frames, joint_error_median_mm, joint_error_max_mm,\n"
    "                        joint_error_mean_mm, centre_error_median_mm, time_s,\n"
    "                        frames_per_s, per_joint_mm and per_joint_max_mm (by\n"
    "                        canonical name), marker_offsets_mm, map, body,\n"
    "                        calibration. --tracks: frames, reprojection_rms_px,\n"
    "                        per_camera_rms_px, per_tag_rms_px, flagged_frames,\n"
    "                        bridged_joint_frames (a joint whose tags were all\n"
    "                        unseen, interpolated),\n"
    "                        body, placements, iterations, time_s\n"
    "  --threads N           worker threads (default 2). --tracks: the subject\n"
    "                        calibration's two starts, and the two halves of\n"
    "                        the tracking and of the clip smoother, run side by\n"
    "                        side; the result is the same for any N, bit for bit\n"
    "  -h, --help            this text\n"
    "\n"
    "examples:\n"
    "  poise fit --clip walk.bvh -o walk_canonical.bvh --report walk_fit.json\n"
    "  poise fit --tracks rom.csv --rig rig.json --layout layout.json --neutral 0:29\n"
    "            -o rom.bvh --save-subject anna.json\n"
    "  poise fit --tracks take2.csv --rig rig.json --subject anna.json -o take2.bvh\n"
    "\n"
    "--tracks shows each stage (tracking, calibrating, smoothing) and the time it\n"
    "started on stderr when that is a terminal. Exit status 0 on success; on failure\n"
    "one line 'poise: error: ...' on stderr and no output file is written.\n";

typedef struct fit_args {
    const char *clip, *map, *out, *report, *tracks, *rig, *layout, *subject, *save_subject;
    int unit; /* -1: detect */
    long threads;
    int no_offsets, no_placements, no_proportions, frame_by_frame;
    int neutral_first, neutral_last; /* --neutral A:B, inclusive; last < first: none */
    double fps;
    double smoothness;       /* < 0: the default */
    long calibration_frames; /* 0: the default */
} fit_args;

static int parse_args(int argc, char **argv, fit_args *a, int *done) {
    memset(a, 0, sizeof *a);
    a->unit = -1;
    a->threads = 2;
    a->fps = 0; /* from the tracks file, else 30 */
    a->smoothness = -1;
    a->neutral_first = 0, a->neutral_last = -1;
    *done = 0;
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        const char **slot = NULL;
        if (cli_is_help(s)) {
            fputs(fit_help, stdout);
            *done = 1;
            return 0;
        } else if (!strcmp(s, "--no-offsets")) {
            a->no_offsets = 1;
            continue;
        } else if (!strcmp(s, "--no-placements")) {
            a->no_placements = 1;
            continue;
        } else if (!strcmp(s, "--no-proportions")) {
            a->no_proportions = 1;
            continue;
        } else if (!strcmp(s, "--frame-by-frame")) {
            a->frame_by_frame = 1;
            continue;
        }
        if (!strcmp(s, "--clip"))
            slot = &a->clip;
        else if (!strcmp(s, "--map"))
            slot = &a->map;
        else if (!strcmp(s, "-o") || !strcmp(s, "--output"))
            slot = &a->out;
        else if (!strcmp(s, "--report"))
            slot = &a->report;
        else if (!strcmp(s, "--tracks"))
            slot = &a->tracks;
        else if (!strcmp(s, "--rig"))
            slot = &a->rig;
        else if (!strcmp(s, "--layout"))
            slot = &a->layout;
        else if (!strcmp(s, "--subject"))
            slot = &a->subject;
        else if (!strcmp(s, "--save-subject"))
            slot = &a->save_subject;
        else if (strcmp(s, "--unit") && strcmp(s, "--threads") && strcmp(s, "--fps") &&
                 strcmp(s, "--neutral") && strcmp(s, "--smoothness") &&
                 strcmp(s, "--calibration-frames"))
            return cli_fail("fit: unknown option '%s' (poise fit --help)", s);
        if (i + 1 >= argc) return cli_fail("fit: %s needs a value (poise fit --help)", s);
        const char *v = argv[++i];
        if (slot) {
            *slot = v;
        } else if (!strcmp(s, "--unit")) {
            poise_unit u;
            poise_error err;
            if (poise_unit_parse(v, &u, &err)) return cli_fail("fit: --unit: %s", err.message);
            a->unit = (int)u;
        } else if (!strcmp(s, "--fps")) {
            if (cli_parse_double("fit: --fps", v, &a->fps)) return -1;
            if (!(a->fps >= POISE_FPS_MIN && a->fps <= POISE_FPS_MAX))
                return cli_fail("fit: --fps must be in [%g, %g] frames/s, not %s", POISE_FPS_MIN,
                                POISE_FPS_MAX, v);
        } else if (!strcmp(s, "--smoothness")) {
            if (cli_parse_double("fit: --smoothness", v, &a->smoothness)) return -1;
            if (!(a->smoothness >= 0 && a->smoothness <= 1e6))
                return cli_fail("fit: --smoothness must be in [0, 1e6], not %s", v);
        } else if (!strcmp(s, "--calibration-frames")) {
            if (cli_parse_int("fit: --calibration-frames", v, 2, 100000, &a->calibration_frames))
                return -1;
        } else if (!strcmp(s, "--neutral")) {
            long first, last;
            if (cli_parse_frame_range("fit: --neutral", v, 0, 1, &first, &last)) return -1;
            a->neutral_first = (int)first, a->neutral_last = (int)last;
        } else if (cli_parse_int("fit: --threads", v, 1, 64, &a->threads)) {
            return -1;
        }
    }
    if (!a->clip == !a->tracks)
        return cli_fail("fit: give either --clip SOURCE.bvh or --tracks TRACKS.csv (poise fit "
                        "--help)");
    if (a->tracks && (!a->rig || !a->layout == !a->subject))
        return cli_fail("fit: --tracks needs --rig RIG.json and either --layout LAYOUT.json or "
                        "--subject SUBJECT.json");
    if (a->clip && (a->rig || a->layout || a->subject || a->save_subject))
        return cli_fail("fit: --rig, --layout, --subject and --save-subject go with --tracks, "
                        "not --clip");
    if (a->subject && (a->neutral_last >= a->neutral_first || a->calibration_frames ||
                       a->no_placements || a->no_proportions))
        return cli_fail("fit: --subject is calibrated already: --neutral, --calibration-frames, "
                        "--no-placements and --no-proportions do not apply");
    if (a->clip && a->neutral_last >= a->neutral_first)
        return cli_fail("fit: --neutral goes with --tracks, not --clip");
    if (!a->out) return cli_fail("fit: missing -o OUTPUT.bvh (poise fit --help)");
    return 0;
}

/* The rig map: --map as a preset name or a file; default canonical, preset,
 * heuristic. */
static int choose_map(const fit_args *a, const poise_clip *clip, poise_rigmap *map,
                      poise_error *err) {
    if (a->map) {
        for (int i = 0; i < poise_rigmap_preset_count(); i++)
            if (!strcmp(a->map, poise_rigmap_preset_name(i)))
                return poise_rigmap_from_preset(clip, a->map, map, err);
        FILE *f = fopen(a->map, "rb");
        if (!f) {
            char names[256] = "";
            for (int i = 0; i < poise_rigmap_preset_count(); i++)
                snprintf(names + strlen(names), sizeof names - strlen(names), "%s%s", i ? ", " : "",
                         poise_rigmap_preset_name(i));
            return poise_error_set(
                err, "--map '%s' is neither a preset (%s) nor a readable map file", a->map, names);
        }
        fclose(f);
        return poise_rigmap_load(a->map, clip, map, err);
    }
    if (poise_fit_rigmap_canonical(clip, map)) return 0;
    poise_rigmap_guess(clip, map);
    return 0;
}

static json_t *vec_mm(poise_vec3 v) {
    json_t *a = json_array();
    json_array_append_new(a, json_real(1e3 * v.x));
    json_array_append_new(a, json_real(1e3 * v.y));
    json_array_append_new(a, json_real(1e3 * v.z));
    return a;
}

static json_t *num_or_null(double v) {
    return isfinite(v) ? json_real(v) : json_null();
}

static json_t *fit_body_json(const poise_body *b) {
    json_t *o = json_object(), *bones = json_object();
    json_object_set_new(o, "height_m", json_real(poise_body_rest_height(b)));
    for (int i = 0; i < POISE_BONE_COUNT; i++)
        json_object_set_new(bones, poise_bone_name(i), json_real(poise_body_length(b, i)));
    json_object_set_new(o, "bones_m", bones);
    return o;
}

static int fit_write_report(const char *path, json_t *o, poise_error *err) {
    char *text = json_dumps(o, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(10));
    if (!text) return poise_error_set(err, "%s: out of memory", path);
    size_t len = strlen(text);
    text[len] = '\n'; /* the NUL becomes the final newline (len + 1 bytes written) */
    int rc = poise_atomic_write(path, text, len + 1, err);
    free(text);
    return rc;
}

static int write_clip_report(const fit_args *a, const poise_clip *clip, const poise_rigmap *map,
                             const poise_fit_clip_result *r, poise_error *err) {
    json_t *o = json_object();
    json_object_set_new(o, "source", json_string(a->clip));
    json_object_set_new(o, "frames", json_integer(r->nframes));
    json_object_set_new(o, "frame_time", json_real(r->frame_time));
    json_object_set_new(o, "joint_error_median_mm", json_real(r->error_median_mm));
    json_object_set_new(o, "joint_error_max_mm", json_real(r->error_max_mm));
    json_object_set_new(o, "joint_error_mean_mm", json_real(r->error_mean_mm));
    json_object_set_new(o, "centre_error_median_mm", json_real(r->centre_error_median_mm));
    json_object_set_new(o, "time_s", json_real(r->time_s));
    json_object_set_new(o, "frames_per_s", json_real(r->nframes / r->time_s));
    json_object_set_new(o, "mean_iterations", json_real(r->mean_iterations));
    json_t *pj = json_object(), *pm = json_object(), *off = json_object(), *m = json_object();
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++) {
        const char *name = poise_rigmap_target_name(t);
        int s = map->source[t];
        json_object_set_new(m, name, s >= 0 ? json_string(clip->joints[s].name) : json_null());
        if (!r->mapped[t]) continue;
        json_object_set_new(pj, name, num_or_null(r->target_median_mm[t]));
        json_object_set_new(pm, name, num_or_null(r->target_max_mm[t]));
        json_object_set_new(off, name, vec_mm(r->marker_offset[t]));
    }
    json_object_set_new(o, "per_joint_mm", pj);
    json_object_set_new(o, "per_joint_max_mm", pm);
    json_object_set_new(o, "marker_offsets_mm", off);
    json_t *mo = json_object();
    json_object_set_new(mo, "method", json_string(map->method));
    json_object_set_new(mo, "markers", json_integer(r->nmarkers));
    json_object_set_new(mo, "map", m);
    json_object_set_new(o, "map", mo);
    json_object_set_new(o, "body", fit_body_json(&r->body));
    json_t *c = json_object();
    json_object_set_new(c, "frames", json_integer(r->calibration_frames));
    json_object_set_new(c, "rounds", json_integer(r->calibration_rounds));
    json_object_set_new(c, "iterations", json_integer(r->calibration_iterations));
    json_object_set_new(c, "time_s", json_real(r->calibration_time_s));
    json_object_set_new(o, "calibration", c);
    int rc = fit_write_report(a->report, o, err);
    json_decref(o);
    return rc;
}

static int fit_clip_main(const fit_args *a) {
    poise_bvh_read_options ro;
    poise_bvh_read_options_default(&ro);
    ro.unit = a->unit;
    poise_clip clip;
    poise_error err;
    if (poise_bvh_read(a->clip, &ro, &clip, &err)) return cli_fail_err(&err);
    poise_rigmap map;
    if (choose_map(a, &clip, &map, &err)) {
        poise_clip_free(&clip);
        return cli_fail("fit: %s: %s", a->clip, err.message);
    }
    poise_fit_clip_options opt;
    poise_fit_clip_options_default(&opt);
    opt.threads = (int)a->threads;
    opt.fit_offsets = !a->no_offsets;
    poise_fit_clip_result res;
    if (poise_fit_clip(&clip, &map, &opt, &res, &err)) {
        poise_clip_free(&clip);
        return cli_fail("%s: %s", a->clip, err.message);
    }
    poise_clip out;
    int rc = 0;
    if (poise_canonical_clip_from_poses(&res.body, res.poses, res.nframes, res.frame_time, &out,
                                        &err) ||
        poise_bvh_write(a->out, &out, NULL, &err)) {
        rc = cli_fail_err(&err);
    } else if (a->report && write_clip_report(a, &clip, &map, &res, &err)) {
        rc = cli_fail_err(&err);
    }
    poise_clip_free(&out);
    poise_fit_clip_result_free(&res);
    poise_clip_free(&clip);
    return rc;
}

/* The fitted subject: the layout with the calibrated placements and the body's
 * proportions (data-synthetic/layout.h), for --subject on later takes. */
static int save_subject(const char *path, const poise_layout *layout,
                        const poise_fit_tracks_result *r, poise_error *err) {
    poise_layout s;
    if (poise_layout_copy(&s, layout, err)) return -1;
    for (int t = 0; t < r->ntags && t < s.ntags; t++)
        s.tags[t].pose = r->tags[t].pose;
    poise_layout_set_body(&s, &r->body);
    int rc = poise_layout_save(path, &s, err);
    poise_layout_free(&s);
    return rc;
}

static int write_tracks_report(const fit_args *a, const poise_rig *rig,
                               const poise_fit_tracks_result *r, const poise_fit_tag *nominal,
                               poise_error *err) {
    json_t *o = json_object();
    json_object_set_new(o, "tracks", json_string(a->tracks));
    json_object_set_new(o, "frames", json_integer(r->nframes));
    json_object_set_new(o, "reprojection_rms_px", json_real(r->rms_px));
    json_object_set_new(o, "corners_used", json_integer(r->corners_used));
    json_t *pc = json_object();
    for (int c = 0; c < r->ncameras; c++)
        json_object_set_new(pc, rig->cameras[c].name, num_or_null(r->camera_rms_px[c]));
    json_object_set_new(o, "per_camera_rms_px", pc);
    json_t *pt = json_object(), *pl = json_object();
    for (int t = 0; t < r->ntags; t++) {
        char id[32];
        snprintf(id, sizeof id, "%d", r->tags[t].id);
        json_object_set_new(pt, id, num_or_null(r->tag_rms_px[t]));
        json_t *e = json_object();
        json_object_set_new(e, "segment", json_string(poise_joint_name(r->tags[t].joint)));
        json_object_set_new(e, "position_mm", vec_mm(r->tags[t].pose.pos));
        json_object_set_new(
            e, "moved_mm",
            json_real(1e3 * poise_v3_dist(r->tags[t].pose.pos, nominal[t].pose.pos)));
        json_object_set_new(
            e, "turned_deg",
            json_real(poise_quat_angle_between(r->tags[t].pose.rot, nominal[t].pose.rot) /
                      POISE_DEG));
        json_object_set_new(pl, id, e);
    }
    json_object_set_new(o, "per_tag_rms_px", pt);
    json_t *fl = json_array();
    for (int f = 0; f < r->nframes; f++)
        if (r->flagged[f]) json_array_append_new(fl, json_integer(f));
    json_object_set_new(o, "flagged_frames", fl);
    json_object_set_new(o, "flagged_count", json_integer(r->nflagged));
    json_object_set_new(o, "bridged_joint_frames", json_integer(r->bridged_joint_frames));
    json_object_set_new(o, "neutral_frames_used", json_integer(r->neutral_frames_used));
    json_object_set_new(o, "body", fit_body_json(&r->body));
    json_object_set_new(o, "placements", pl);
    json_object_set_new(o, "mean_iterations", json_real(r->mean_iterations));
    json_object_set_new(o, "time_s", json_real(r->time_s));
    json_object_set_new(o, "calibration_time_s", json_real(r->calibration_time_s));
    json_object_set_new(o, "frames_per_s", json_real(r->nframes / r->time_s));
    int rc = fit_write_report(a->report, o, err);
    json_decref(o);
    return rc;
}

/* Progress of fit --tracks on a terminal: each stage and the time when it
 * started, on one line rewritten in place (a 30 frames/s take calibrates for a
 * minute). */
typedef struct fit_progress {
    double t0;
    int open; /* a line without its newline is on the terminal */
} fit_progress;

static void fit_progress_line(void *ctx, const char *stage, int done, int total) {
    fit_progress *p = ctx;
    double s = cli_now_s() - p->t0;
    if (done >= total)
        fprintf(stderr, "\rfit: done in %.1f s\033[K\n", s);
    else
        fprintf(stderr, "\rfit: %s, stage %d of %d, %.0f s\033[K", stage, done + 1, total, s);
    p->open = done < total;
    fflush(stderr);
}

/* Loads the three inputs and converts them to fit/'s plain types (the layout
 * reader lives in data-synthetic/, which fit/ does not depend on). */
static int fit_tracks_main(const fit_args *a) {
    poise_error err;
    poise_tracks tracks;
    memset(&tracks, 0, sizeof tracks);
    poise_rig rig = {0, NULL};
    poise_layout layout;
    memset(&layout, 0, sizeof layout);
    poise_body subject_body;
    poise_fit_detection *det = NULL;
    poise_fit_tag *tags = NULL;
    poise_fit_tracks_result res;
    memset(&res, 0, sizeof res);
    poise_clip out;
    poise_clip_init(&out);
    int rc = 1;
    if (poise_tracks_load(a->tracks, &tracks, &err) || poise_rig_load(a->rig, &rig, &err) ||
        poise_layout_load(a->subject ? a->subject : a->layout, &layout, &err)) {
        cli_fail_err(&err);
        goto done;
    }
    /* --subject needs a body; a subject given as --layout brings one too, the
     * calibration's start (else the default body would silently replace the
     * proportions it carries). */
    const int with_body = a->subject || layout.has_body;
    if (with_body && poise_layout_body(&layout, &subject_body, &err)) {
        cli_fail("fit: %s: %s%s", a->subject ? a->subject : a->layout, err.message,
                 layout.has_body ? ""
                                 : ": not a subject file (poise fit --save-subject writes one; "
                                   "a layout goes with --layout)");
        goto done;
    }
    det = malloc(sizeof *det * (tracks.count ? tracks.count : 1));
    tags = malloc(sizeof *tags * (size_t)(layout.ntags ? layout.ntags : 1));
    if (!det || !tags) {
        cli_fail("fit: out of memory");
        goto done;
    }
    for (size_t i = 0; i < tracks.count; i++) {
        det[i].frame = tracks.rows[i].frame;
        det[i].camera = tracks.rows[i].camera;
        det[i].tag_id = tracks.rows[i].tag_id;
        memcpy(det[i].corners, tracks.rows[i].corners, sizeof det[i].corners);
    }
    for (int t = 0; t < layout.ntags; t++) {
        tags[t].id = layout.tags[t].id;
        tags[t].joint = layout.tags[t].joint;
        tags[t].size = layout.tags[t].size;
        tags[t].pose = layout.tags[t].pose;
    }
    if (tracks.ncameras > rig.ncameras) {
        cli_fail("fit: %s uses %d cameras but %s has %d", a->tracks, tracks.ncameras, a->rig,
                 rig.ncameras);
        goto done;
    }
    int nframes = tracks.nframes > 0 ? tracks.nframes : 1;
    poise_fit_tracks_options opt;
    poise_fit_tracks_options_default(&opt);
    opt.fit_placements = !a->no_placements;
    opt.fit_proportions = !a->no_proportions;
    double fps = a->fps > 0 ? a->fps : tracks.fps > 0 ? tracks.fps : 30;
    opt.fps = fps;
    opt.neutral_first = a->neutral_first, opt.neutral_end = a->neutral_last + 1;
    opt.smooth_clip = !a->frame_by_frame;
    if (a->smoothness >= 0) opt.smoothness = a->smoothness;
    if (a->calibration_frames > 0) {
        opt.calibration_frames = (int)a->calibration_frames;
        opt.final_calibration_frames = 3 * (int)a->calibration_frames;
    }
    opt.threads = (int)a->threads;
    fit_progress progress = {cli_now_s(), 0};
    if (isatty(STDERR_FILENO)) opt.progress = fit_progress_line, opt.progress_ctx = &progress;
    if (with_body) opt.body = &subject_body;
    if (a->subject) opt.fit_placements = opt.fit_proportions = 0;
    if (poise_fit_tracks(det, (long)tracks.count, nframes, rig.cameras, rig.ncameras, tags,
                         layout.ntags, &opt, &res, &err)) {
        if (progress.open) fputc('\n', stderr); /* the error on a line of its own */
        cli_fail("%s: %s", a->tracks, err.message);
        goto done;
    }
    if (poise_canonical_clip_from_poses(&res.body, res.poses, res.nframes, 1.0 / fps, &out, &err) ||
        poise_bvh_write(a->out, &out, NULL, &err) ||
        (a->report && write_tracks_report(a, &rig, &res, tags, &err)) ||
        (a->save_subject && save_subject(a->save_subject, &layout, &res, &err))) {
        cli_fail_err(&err);
        goto done;
    }
    rc = 0;
done:
    poise_clip_free(&out);
    poise_fit_tracks_result_free(&res);
    free(det), free(tags);
    poise_layout_free(&layout);
    poise_rig_free(&rig);
    poise_tracks_free(&tracks);
    return rc;
}

int cmd_fit(int argc, char **argv) {
    fit_args a;
    int done;
    if (parse_args(argc, argv, &a, &done)) return 1;
    if (done) return 0;
    const char *outputs[] = {a.out, a.report, a.save_subject};
    if (cli_check_outputs(outputs, 3)) return 1;
    if (a.tracks) return fit_tracks_main(&a);
    return fit_clip_main(&a);
}
