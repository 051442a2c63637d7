/* poise calibrate: camera intrinsics, multi-camera extrinsics and the floor frame
 * from board videos or stills; writes a rig file and a report. */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "poise/atomic_file.h"
#include "poise/calib.h"
#include "poise/rig.h"
#include "poise/track.h"
#include "poise/video.h"

static const char calibrate_help[] =
    "usage: poise calibrate (--board B.json | --chessboard CxR --square S) VIDEO... -o RIG.json\n"
    "       poise calibrate --board B.json --images IMG... -o RIG.json\n"
    "\n"
    "Intrinsics (pinhole + OpenCV's k1 k2 p1 p2 k3) for each camera from a video of a\n"
    "board moved through its view (one video per camera, in rig order), extrinsics\n"
    "from frames where several cameras see the board at once (--sync) or from one\n"
    "still per camera of a board lying on the floor (--floor), refined jointly, and\n"
    "the world frame from the floor board (origin at its centre, Y up, floor y = 0).\n"
    "Writes the rig file `poise track` and `poise fit` read. docs/calibration.md is\n"
    "the step-by-step guide.\n"
    "\n"
    "options:\n"
    "  -o, --output RIG.json   rig file to write (required; atomic)\n"
    "  --board B.json          AprilTag grid board (poise board --save writes one)\n"
    "  --chessboard CxR        chessboard of C x R inner corners, with --square S (m)\n"
    "  --images                positional arguments are stills of ONE camera\n"
    "  --names a,b,...         camera names (default cam0, cam1, ...)\n"
    "  --sync                  the videos are synchronised: the same frame number is\n"
    "                          the same instant in every video\n"
    "  --floor-frame N         with --sync: frame N shows the board lying on the floor\n"
    "  --floor IMG...          one still per camera (same instant) of a board lying\n"
    "                          face up on the floor; ends at the next option\n"
    "  --floor-board B.json    the floor board, if not the --board one\n"
    "  --floor-height M        height of the floor board's printed face above the\n"
    "                          floor, metres (default 0)\n"
    "  --intrinsics RIG.json   keep these cameras' intrinsics; solve extrinsics only\n"
    "  --every N               use every Nth video frame (default 1)\n"
    "  --max-views N           views per camera for intrinsics (default 50)\n"
    "  --fix-k3                hold k3 = 0 (few views, or a mild lens)\n"
    "  --threads N             detection threads (default 2)\n"
    "  --decimate D            detector decimation (default 1: full resolution, the\n"
    "                          most accurate corners; 2 is ~2x faster)\n"
    "  --refine-edges 0|1      detector edge refinement (default 1)\n"
    "  --report FILE           JSON report: per camera intrinsics, rms_px, per view\n"
    "                          RMS, flagged views and why, warnings\n"
    "  --truth RIG.json        the true cameras (synthetic data, rig order): print and\n"
    "                          report each camera's focal and principal-point error,\n"
    "                          the true model's reprojection over the image, centre\n"
    "                          and rotation error\n"
    "  -h, --help              this text\n"
    "\n"
    "Prints per camera: rms_px (reprojection RMS of its good views with the final\n"
    "model), views used and flagged. A good calibration has rms_px below ~0.5 px and\n"
    "coverage near 100%; docs/calibration.md explains what to do otherwise.\n"
    "\n"
    "example:\n"
    "  poise calibrate --board calib/board.json calib/cam0.avi calib/cam1.avi \\\n"
    "      --floor calib/floor_cam0.png calib/floor_cam1.png \\\n"
    "      --floor-board calib/floor_board.json -o rig.json --report calib.json\n";

#define FLOOR_FRAME 1000000000 /* frame number given to floor stills: after any video */

typedef struct cam_views {
    poise_calib_view *v;
    int n, cap;
} cam_views;

static int push_view(cam_views *cv, poise_calib_view *v) {
    if (cv->n == cv->cap) {
        int cap = cv->cap ? 2 * cv->cap : 64;
        poise_calib_view *p = realloc(cv->v, (size_t)cap * sizeof *p);
        if (!p) return -1;
        cv->v = p, cv->cap = cap;
    }
    cv->v[cv->n++] = *v;
    return 0;
}

/* Views of one camera from track rows (sorted by frame, camera). */
static int views_from_tracks(const poise_board *b, const poise_tracks *t, int cam, int frame_off,
                             int width, int height, cam_views *out, poise_error *err) {
    size_t i = 0;
    while (i < t->count) {
        size_t j = i;
        while (j < t->count && t->rows[j].frame == t->rows[i].frame)
            j++;
        size_t a = i;
        while (a < j && t->rows[a].camera != cam)
            a++;
        size_t z = a;
        while (z < j && t->rows[z].camera == cam)
            z++;
        if (z > a) {
            poise_calib_view v;
            if (poise_calib_view_from_tracks(b, &t->rows[a], z - a, t->rows[i].frame + frame_off,
                                             width, height, POISE_CALIB_BORDER_PX, &v, err))
                return -1;
            if (v.npoints > 0 && push_view(out, &v)) return poise_error_set(err, "out of memory");
            if (v.npoints == 0) poise_calib_view_free(&v);
        }
        i = j;
    }
    return 0;
}

static int chessboard_video(const poise_board *b, const char *path, int every, cam_views *out,
                            int *w, int *h, poise_error *err) {
    poise_video_reader *r;
    if (poise_video_reader_open(path, &r, err)) return -1;
    *w = poise_video_reader_width(r), *h = poise_video_reader_height(r);
    poise_image frame = {0};
    int f = 0, rc = 0, got;
    while ((got = poise_video_reader_read_gray(r, &frame, err)) == 1) {
        if (f % every == 0) {
            poise_calib_view v;
            int fr = poise_calib_find_chessboard(b, &frame, f, &v, err);
            if (fr < 0 || (fr == 1 && push_view(out, &v))) {
                rc = -1;
                break;
            }
        }
        f++;
    }
    if (got < 0) rc = poise_error_prefix(err, "%s: frame %d", path, f);
    poise_image_free(&frame);
    poise_video_reader_close(r);
    return rc;
}

static json_t *comparison_json(const poise_calib_comparison *c) {
    json_t *o = json_object();
    json_object_set_new(o, "fx_rel", json_real(c->fx_rel));
    json_object_set_new(o, "fy_rel", json_real(c->fy_rel));
    json_object_set_new(o, "principal_px", json_real(c->principal_px));
    json_object_set_new(o, "model_worst_px", json_real(c->model_worst_px));
    json_object_set_new(o, "model_rms_px", json_real(c->model_rms_px));
    json_object_set_new(o, "centre_m", json_real(c->centre_m));
    json_object_set_new(o, "rotation_deg", json_real(c->rotation_deg));
    return o;
}

/* truth: NULL, or one comparison per camera (the "truth" object of each camera). */
static json_t *report_json(const poise_calib_report *rep, const poise_rig *rig,
                           const poise_calib_comparison *truth, const char *out) {
    json_t *root = json_object(), *cams = json_array(), *warns = json_array();
    json_object_set_new(root, "command", json_string("calibrate"));
    json_object_set_new(root, "output", json_string(out));
    json_object_set_new(root, "rms_px", json_real(rep->rms_px));
    json_object_set_new(root, "joint_iterations", json_integer(rep->joint_iterations));
    json_object_set_new(root, "shared_frames", json_integer(rep->shared_frames));
    json_object_set_new(root, "floor_cameras", json_integer(rep->floor_cameras));
    for (int c = 0; c < rep->ncameras; c++) {
        const poise_calib_camera_report *cr = &rep->cameras[c];
        const poise_camera *cam = &rig->cameras[c];
        json_t *o = json_object(), *bad = json_array(), *dist = json_array();
        json_object_set_new(o, "name", json_string(cr->name));
        json_object_set_new(o, "fx", json_real(cam->fx));
        json_object_set_new(o, "fy", json_real(cam->fy));
        json_object_set_new(o, "cx", json_real(cam->cx));
        json_object_set_new(o, "cy", json_real(cam->cy));
        for (int i = 0; i < 5; i++)
            json_array_append_new(dist, json_real(cam->dist[i]));
        json_object_set_new(o, "dist", dist);
        json_object_set_new(o, "rms_px", json_real(isfinite(cr->rms_px) ? cr->rms_px : -1));
        json_object_set_new(o, "intrinsics_rms_px", json_real(cr->intrinsics_rms_px));
        json_object_set_new(o, "views", json_integer(cr->views));
        json_object_set_new(o, "views_used", json_integer(cr->views_used));
        json_object_set_new(o, "views_bad", json_integer(cr->views_bad));
        json_object_set_new(o, "coverage", json_real(cr->coverage));
        for (int i = 0; i < cr->views; i++) {
            const poise_calib_view_report *v = &cr->per_view[i];
            if (!v->bad) continue;
            json_t *b = json_object();
            json_object_set_new(b, "frame", json_integer(v->frame));
            json_object_set_new(b, "points", json_integer(v->npoints));
            if (isfinite(v->rms_px)) json_object_set_new(b, "rms_px", json_real(v->rms_px));
            json_object_set_new(b, "reason", json_string(v->reason));
            json_array_append_new(bad, b);
        }
        json_object_set_new(o, "bad_views", bad);
        if (truth) json_object_set_new(o, "truth", comparison_json(&truth[c]));
        json_array_append_new(cams, o);
    }
    for (int i = 0; i < rep->nwarnings; i++)
        json_array_append_new(warns, json_string(rep->warnings[i]));
    json_object_set_new(root, "cameras", cams);
    json_object_set_new(root, "warnings", warns);
    return root;
}

int cmd_calibrate(int argc, char **argv) {
    const char *out = NULL, *board_path = NULL, *floor_board_path = NULL, *names = NULL,
               *intr_path = NULL, *report = NULL, *truth_path = NULL;
    long ccols = 0, crows = 0, every = 1, max_views = 50, threads = 2, floor_frame = -1,
         decimate = 1, refine_edges = 1;
    double square = 0, floor_height = 0;
    int images = 0, sync = 0, fix_k3 = 0, in_floor = 0, rc = 0;
    const char **inputs = calloc((size_t)argc, sizeof *inputs),
               **floors = calloc((size_t)argc, sizeof *floors);
    int ninputs = 0, nfloors = 0;
    if (!inputs || !floors) return cli_fail("calibrate: out of memory");
    for (int i = 1; i < argc && !rc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc;
        if (a[0] == '-' && a[1]) in_floor = 0;
        if (cli_is_help(a)) {
            fputs(calibrate_help, stdout);
            free(inputs), free(floors);
            return 0;
        } else if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && has) {
            out = argv[++i];
        } else if (!strcmp(a, "--board") && has) {
            board_path = argv[++i];
        } else if (!strcmp(a, "--floor-board") && has) {
            floor_board_path = argv[++i];
        } else if (!strcmp(a, "--chessboard") && has) {
            char tail;
            if (sscanf(argv[++i], "%ldx%ld%c", &ccols, &crows, &tail) != 2 || ccols < 2 ||
                crows < 2)
                rc = cli_fail("calibrate: --chessboard '%s': expected CxR inner corners, e.g. 9x6",
                              argv[i]);
        } else if (!strcmp(a, "--square") && has) {
            rc = cli_parse_double(a, argv[++i], &square);
        } else if (!strcmp(a, "--images")) {
            images = 1;
        } else if (!strcmp(a, "--names") && has) {
            names = argv[++i];
        } else if (!strcmp(a, "--sync")) {
            sync = 1;
        } else if (!strcmp(a, "--floor-frame") && has) {
            rc = cli_parse_int(a, argv[++i], 0, FLOOR_FRAME - 1, &floor_frame);
        } else if (!strcmp(a, "--floor-height") && has) {
            rc = cli_parse_double(a, argv[++i], &floor_height);
        } else if (!strcmp(a, "--floor")) {
            in_floor = 1;
        } else if (!strcmp(a, "--intrinsics") && has) {
            intr_path = argv[++i];
        } else if (!strcmp(a, "--every") && has) {
            rc = cli_parse_int(a, argv[++i], 1, 100000, &every);
        } else if (!strcmp(a, "--max-views") && has) {
            rc = cli_parse_int(a, argv[++i], 3, 10000, &max_views);
        } else if (!strcmp(a, "--fix-k3")) {
            fix_k3 = 1;
        } else if (!strcmp(a, "--threads") && has) {
            rc = cli_parse_int(a, argv[++i], 1, 64, &threads);
        } else if (!strcmp(a, "--decimate") && has) {
            rc = cli_parse_int(a, argv[++i], 1, 8, &decimate);
        } else if (!strcmp(a, "--refine-edges") && has) {
            rc = cli_parse_int(a, argv[++i], 0, 1, &refine_edges);
        } else if (!strcmp(a, "--report") && has) {
            report = argv[++i];
        } else if (!strcmp(a, "--truth") && has) {
            truth_path = argv[++i];
        } else if (a[0] == '-' && a[1]) {
            rc = cli_fail("calibrate: unknown or incomplete option '%s' (poise calibrate --help)",
                          a);
        } else if (in_floor) {
            floors[nfloors++] = a;
        } else {
            inputs[ninputs++] = a;
        }
    }
    poise_error err;
    poise_board board, floor_board;
    cam_views *views = NULL;
    poise_calib_input *cin = NULL;
    poise_rig rig = {0}, intr = {0}, truth = {0};
    poise_calib_comparison *cmp = NULL;
    poise_calib_report rep = {0};
    char(*cam_names)[POISE_CAMERA_NAME_MAX] = NULL;
    int ncams = images ? 1 : ninputs;
    if (rc) goto done;
    if (!out) {
        rc = cli_fail("calibrate: no output: give -o RIG.json");
        goto done;
    }
    if (!ninputs) {
        rc = cli_fail("calibrate: no %s given", images ? "images" : "videos");
        goto done;
    }
    const char *outputs[] = {out, report};
    if ((rc = cli_check_outputs(outputs, 2))) goto done;
    if (ncams > POISE_TRACKS_MAX_CAMERAS) {
        rc = cli_fail("calibrate: %d cameras (max %d)", ncams, POISE_TRACKS_MAX_CAMERAS);
        goto done;
    }
    if (board_path) {
        if (poise_board_load(board_path, &board, &err)) {
            rc = cli_fail_err(&err);
            goto done;
        }
    } else if (ccols) {
        if (!(square > 0)) {
            rc = cli_fail("calibrate: --chessboard needs --square S (the square side, metres)");
            goto done;
        }
        if (poise_board_make_chessboard(&board, (int)ccols, (int)crows, square, &err)) {
            rc = cli_fail_err(&err);
            goto done;
        }
    } else {
        rc = cli_fail("calibrate: give the board: --board B.json or --chessboard CxR --square S");
        goto done;
    }
    floor_board = board;
    if (floor_board_path && poise_board_load(floor_board_path, &floor_board, &err)) {
        rc = cli_fail_err(&err);
        goto done;
    }
    if (nfloors && nfloors != ncams) {
        rc = cli_fail("calibrate: %d --floor stills for %d cameras: give one per camera, in the "
                      "same order",
                      nfloors, ncams);
        goto done;
    }
    if (floor_frame >= 0 && !sync) {
        rc = cli_fail("calibrate: --floor-frame needs --sync (synchronised videos)");
        goto done;
    }
    if (nfloors && floor_board.type != POISE_BOARD_APRILTAG_GRID) {
        rc = cli_fail("calibrate: the floor board must be an AprilTag grid (a chessboard's "
                      "orientation is ambiguous)");
        goto done;
    }
    if (intr_path) {
        if (poise_rig_load(intr_path, &intr, &err)) {
            rc = cli_fail_err(&err);
            goto done;
        }
        if (intr.ncameras != ncams) {
            rc = cli_fail("calibrate: %s has %d cameras but %d inputs were given", intr_path,
                          intr.ncameras, ncams);
            goto done;
        }
    }
    if (truth_path) {
        if (poise_rig_load(truth_path, &truth, &err)) {
            rc = cli_fail_err(&err);
            goto done;
        }
        if (truth.ncameras != ncams) {
            rc = cli_fail("calibrate: --truth %s has %d cameras but %d inputs were given",
                          truth_path, truth.ncameras, ncams);
            goto done;
        }
    }
    cam_names = calloc((size_t)ncams, sizeof *cam_names);
    views = calloc((size_t)ncams, sizeof *views);
    cin = calloc((size_t)ncams, sizeof *cin);
    if (!cam_names || !views || !cin) {
        rc = cli_fail("calibrate: out of memory");
        goto done;
    }
    for (int c = 0; c < ncams; c++) {
        snprintf(cam_names[c], sizeof cam_names[c], "cam%d", c);
        if (intr_path) snprintf(cam_names[c], sizeof cam_names[c], "%s", intr.cameras[c].name);
    }
    if (names) {
        const char *s = names;
        for (int c = 0; c < ncams && *s; c++) {
            size_t n = strcspn(s, ",");
            if (n == 0 || n >= POISE_CAMERA_NAME_MAX) {
                rc = cli_fail("calibrate: --names '%s': empty or too long name", names);
                goto done;
            }
            memcpy(cam_names[c], s, n);
            cam_names[c][n] = '\0';
            s += n + (s[n] == ',');
        }
    }

    /* Detection. */
    poise_track_options to;
    poise_track_options_default(&to);
    to.roi = 0; /* boards move fast in sweeps; every frame full-frame */
    to.threads = (int)threads;
    to.frame_step = (int)every;
    to.tag.family = board.family;
    /* Full resolution with edge refinement. On studio4's synthetic sweeps (150 views
     * per camera) refine-edges 0 left focal lengths up to +0.055 % off and the true
     * model 0.26-0.96 px from the truth over the image; refine-edges 1 gave
     * -0.02..+0.01 % and 0.02-0.17 px (decimate 2 doubled the focal error). */
    to.tag.decimate = (double)decimate;
    to.tag.refine_edges = (int)refine_edges;
    for (int c = 0; c < ncams; c++) {
        cin[c].name = cam_names[c];
        if (board.type == POISE_BOARD_CHESSBOARD) {
            if (images) {
                for (int i = 0; i < ninputs; i++) {
                    poise_image img;
                    if (poise_image_load_gray(inputs[i], &img, &err)) {
                        rc = cli_fail_err(&err);
                        goto done;
                    }
                    cin[c].width = img.width, cin[c].height = img.height;
                    poise_calib_view v;
                    int fr = poise_calib_find_chessboard(&board, &img, i, &v, &err);
                    poise_image_free(&img);
                    if (fr < 0) {
                        rc = cli_fail_err(&err);
                        goto done;
                    }
                    if (fr == 0)
                        cli_warn("calibrate: %s: no %dx%d chessboard found", inputs[i], board.cols,
                                 board.rows);
                    else if (push_view(&views[c], &v)) {
                        rc = cli_fail("calibrate: out of memory");
                        goto done;
                    }
                }
            } else if (chessboard_video(&board, inputs[c], (int)every, &views[c], &cin[c].width,
                                        &cin[c].height, &err)) {
                rc = cli_fail_err(&err);
                goto done;
            }
        } else {
            poise_tracks t = {0};
            int tr = images ? poise_track_images(inputs, ninputs, &to, &t, NULL, &err)
                            : poise_track_videos(&inputs[c], 1, NULL, NULL, &to, &t, NULL, &err);
            if (tr) {
                rc = cli_fail_err(&err);
                goto done;
            }
            poise_tracks_sort(&t);
            if (images) {
                poise_image img;
                if (poise_image_load_gray(inputs[0], &img, &err)) {
                    poise_tracks_free(&t);
                    rc = cli_fail_err(&err);
                    goto done;
                }
                cin[c].width = img.width, cin[c].height = img.height;
                poise_image_free(&img);
            } else {
                poise_video_reader *r;
                if (poise_video_reader_open(inputs[c], &r, &err)) {
                    poise_tracks_free(&t);
                    rc = cli_fail_err(&err);
                    goto done;
                }
                cin[c].width = poise_video_reader_width(r);
                cin[c].height = poise_video_reader_height(r);
                poise_video_reader_close(r);
            }
            rc = views_from_tracks(&board, &t, 0, 0, cin[c].width, cin[c].height, &views[c], &err);
            poise_tracks_free(&t);
            if (rc) {
                rc = cli_fail_err(&err);
                goto done;
            }
        }
        if (views[c].n == 0)
            cli_warn("calibrate: %s: the board was not found in any %s", cam_names[c],
                     images ? "image" : "frame");
        if (nfloors) {
            poise_track_options fo = to;
            fo.tag.family = floor_board.family;
            poise_tracks t = {0};
            if (poise_track_images(&floors[c], 1, &fo, &t, NULL, &err)) {
                rc = cli_fail_err(&err);
                goto done;
            }
            int before = views[c].n;
            rc = views_from_tracks(&floor_board, &t, 0, FLOOR_FRAME, cin[c].width, cin[c].height,
                                   &views[c], &err);
            poise_tracks_free(&t);
            if (rc) {
                rc = cli_fail_err(&err);
                goto done;
            }
            if (views[c].n == before)
                cli_warn("calibrate: %s: no floor-board tag found in %s", cam_names[c], floors[c]);
        }
        cin[c].views = views[c].v, cin[c].nviews = views[c].n;
    }

    poise_calib_options co;
    poise_calib_options_default(&co);
    co.fix_k3 = fix_k3;
    co.max_views = (int)max_views;
    co.synchronized = sync;
    co.floor_frame = nfloors ? FLOOR_FRAME : (int)floor_frame;
    if (co.floor_frame >= 0 && floor_board.type == POISE_BOARD_APRILTAG_GRID) {
        double w, h, ox, oy;
        poise_board_page_size(&floor_board, &w, &h, &ox, &oy);
        /* the pattern's centre; +z (into the board) puts its face floor_height up */
        co.floor_origin = poise_v3(0.5 * w - ox, 0.5 * h - oy, floor_height);
    }
    if (poise_calib_rig(cin, ncams, intr_path ? intr.cameras : NULL, &co, &rig, &rep, &err)) {
        rc = cli_fail_err(&err);
        goto done;
    }
    if (poise_rig_save(out, &rig, &err)) {
        rc = cli_fail_err(&err);
        goto done;
    }
    for (int c = 0; c < ncams; c++) {
        const poise_calib_camera_report *cr = &rep.cameras[c];
        const poise_camera *cam = &rig.cameras[c];
        printf("%s: %dx%d fx %.2f fy %.2f cx %.2f cy %.2f k1 %.4f k2 %.4f; rms_px %.3f "
               "(intrinsics %.3f), %d/%d views used, %d flagged, coverage %.0f%%\n",
               cr->name, cam->width, cam->height, cam->fx, cam->fy, cam->cx, cam->cy, cam->dist[0],
               cam->dist[1], cr->rms_px, cr->intrinsics_rms_px, cr->views_used, cr->views,
               cr->views_bad, 100 * cr->coverage);
        for (int i = 0; i < cr->views; i++)
            if (cr->per_view[i].bad)
                cli_warn("calibrate: %s: %s %d flagged: %s", cr->name,
                         cr->per_view[i].frame == FLOOR_FRAME ? "floor still" : "view at frame",
                         cr->per_view[i].frame == FLOOR_FRAME ? 0 : cr->per_view[i].frame,
                         cr->per_view[i].reason);
    }
    for (int i = 0; i < rep.nwarnings; i++)
        cli_warn("calibrate: %s", rep.warnings[i]);
    if (truth_path) {
        cmp = calloc((size_t)ncams, sizeof *cmp);
        if (!cmp) {
            rc = cli_fail("calibrate: out of memory");
            goto done;
        }
        for (int c = 0; c < ncams; c++) {
            const poise_calib_comparison *k = &cmp[c];
            if (poise_calib_compare(&truth.cameras[c], &rig.cameras[c], &cmp[c], &err)) {
                rc = cli_fail_err(&err);
                goto done;
            }
            printf("%s vs truth: fx %+.3f%% fy %+.3f%%, principal point %.2f px, true model "
                   "over the image %.3f px (rms %.3f), centre %.2f mm, rotation %.3f deg\n",
                   rep.cameras[c].name, 100 * k->fx_rel, 100 * k->fy_rel, k->principal_px,
                   k->model_worst_px, k->model_rms_px, 1e3 * k->centre_m, k->rotation_deg);
        }
    }
    printf("%s: %d camera%s, rms_px %.3f%s\n", out, ncams, ncams == 1 ? "" : "s", rep.rms_px,
           co.floor_frame >= 0 ? ", world frame from the floor board" : "");
    if (report) {
        json_t *j = report_json(&rep, &rig, cmp, out);
        char *text = json_dumps(j, JSON_INDENT(2) | JSON_REAL_PRECISION(10));
        json_decref(j);
        if (!text || poise_atomic_write(report, text, strlen(text), &err))
            rc = cli_fail("calibrate: cannot write report %s", report);
        free(text);
    }
done:
    if (views)
        for (int c = 0; c < ncams; c++) {
            for (int i = 0; i < views[c].n; i++)
                poise_calib_view_free(&views[c].v[i]);
            free(views[c].v);
        }
    free(views), free(cin), free(cam_names), free(inputs), free(floors);
    poise_rig_free(&rig);
    poise_rig_free(&intr);
    poise_rig_free(&truth);
    free(cmp);
    poise_calib_report_free(&rep);
    return rc;
}
