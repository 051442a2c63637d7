/* poise render: previews of canonical clips: the shaded figure on a floor grid with the
 * COM projection and the support polygon, as a still, a contact sheet, a side-by-side
 * comparison or a video. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "poise/body.h"
#include "poise/bvh.h"
#include "poise/canonical_bvh.h"
#include "poise/image.h"
#include "poise/rig.h"
#include "poise/video.h"
#include "render.h"

static const char render_help[] =
    "usage: poise render CLIP.bvh -o OUT.png|OUT.avi [options]\n"
    "\n"
    "Draws a clip of the canonical rig (as written by poise synth, fit or restyle) as\n"
    "a shaded mannequin on a checker floor (0.5 m cells), with the centre of mass\n"
    "projected on the floor (red dot) and the support polygon (green outline: convex\n"
    "hull of the monitor points of the feet within 2 cm of the floor).\n"
    "\n"
    "  OUT.png   one frame (the first of --frames), or a contact sheet with --sheet\n"
    "  OUT.avi   every frame of --frames as MJPG video at the clip's frame rate\n"
    "\n"
    "options:\n"
    "  -o, --output FILE     OUT.png or OUT.avi (written atomically)\n"
    "  --frames A:B          frames A..B inclusive, 0-based; A: or :B leave an end\n"
    "                        open (default: the whole clip)\n"
    "  --sheet N             N evenly spaced poses of the range side by side, each\n"
    "                        panel centred on its own pose (like the paper's Fig. 6/8)\n"
    "  --compare OTHER.bvh   a second clip drawn in a panel to the right (before |\n"
    "                        after); frames are matched by index\n"
    "  --camera AZ,EL,DIST   orbit camera: azimuth and elevation in degrees (azimuth 0\n"
    "                        = in front of the character, 90 = on its left), distance\n"
    "                        in metres, looking at the pelvis (default 30,10,3.5)\n"
    "  --rig RIG.json        use a camera of a rig file instead (lens included)\n"
    "  --camera-index K      which camera of --rig (default 0)\n"
    "  --size WxH            panel size in pixels (default 640x720; ignored with --rig)\n"
    "  --supersample N       samples per pixel along each axis (default 3 for PNG, 2\n"
    "                        for video)\n"
    "  -h, --help            this text\n"
    "\n"
    "examples:\n"
    "  poise render truth.bvh -o pose.png --frames 40:40\n"
    "  poise render restyled.bvh -o sheet.png --sheet 6\n"
    "  poise render walk.bvh -o cmp.avi --compare walk_proud.bvh --camera 60,15,4\n"
    "\n"
    "A clip of another rig cannot be drawn as the body: bring it onto the canonical\n"
    "rig first (poise fit). Exit status 0 on success; on failure one line\n"
    "'poise: error: ...' on stderr and a non-zero status.\n";

typedef struct render_args {
    const char *clip, *compare, *out, *rig;
    long first, last; /* -1: open */
    long sheet;
    double az, el, dist;
    long cam_index;
    long width, height;
    long supersample;
} render_args;

/* A canonical clip loaded as a body and poses. */
typedef struct loaded_clip {
    poise_body body;
    poise_pose *poses;
    int nframes;
    double frame_time;
} loaded_clip;

static int parse_args(int argc, char **argv, render_args *a, int *done) {
    *done = 0;
    memset(a, 0, sizeof *a);
    a->first = a->last = -1;
    a->az = 30, a->el = 10, a->dist = 3.5;
    a->width = 640, a->height = 720;
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        if (cli_is_help(s)) {
            fputs(render_help, stdout);
            *done = 1;
            return 0;
        }
        if (s[0] != '-') {
            if (a->clip) return cli_fail("render: more than one clip given ('%s')", s);
            a->clip = s;
            continue;
        }
        if (i + 1 >= argc) return cli_fail("render: %s needs a value (poise render --help)", s);
        const char *v = argv[++i];
        if (!strcmp(s, "-o") || !strcmp(s, "--output")) {
            a->out = v;
        } else if (!strcmp(s, "--frames")) {
            if (cli_parse_frame_range("render: --frames", v, 1, 0, &a->first, &a->last)) return 1;
        } else if (!strcmp(s, "--sheet")) {
            if (cli_parse_int(s, v, 1, 64, &a->sheet)) return 1;
        } else if (!strcmp(s, "--compare")) {
            a->compare = v;
        } else if (!strcmp(s, "--camera")) {
            double c[3];
            if (cli_parse_vec3(s, v, c)) return 1;
            if (!(c[2] > 0.1))
                return cli_fail("render: --camera distance %g: expected > 0.1 m", c[2]);
            if (fabs(c[1]) >= 89.9)
                return cli_fail("render: --camera elevation %g: expected within (-90, 90) degrees",
                                c[1]);
            a->az = c[0], a->el = c[1], a->dist = c[2];
        } else if (!strcmp(s, "--rig")) {
            a->rig = v;
        } else if (!strcmp(s, "--camera-index")) {
            if (cli_parse_int(s, v, 0, 1000, &a->cam_index)) return 1;
        } else if (!strcmp(s, "--size")) {
            char *end;
            a->width = strtol(v, &end, 10);
            if (*end != 'x' || a->width < 16 || a->width > 8192)
                return cli_fail("render: --size '%s': expected WxH, e.g. 640x720", v);
            a->height = strtol(end + 1, &end, 10);
            if (*end || a->height < 16 || a->height > 8192)
                return cli_fail("render: --size '%s': expected WxH, e.g. 640x720", v);
        } else if (!strcmp(s, "--supersample")) {
            if (cli_parse_int(s, v, 1, 8, &a->supersample)) return 1;
        } else {
            return cli_fail("render: unknown option '%s' (poise render --help)", s);
        }
    }
    if (!a->clip) return cli_fail("render: no clip given (poise render --help)");
    if (!a->out) return cli_fail("render: no output given: -o OUT.png or -o OUT.avi");
    return 0;
}

static int find_joint(const poise_clip *clip, const char *name) {
    for (int i = 0; i < clip->njoints; i++)
        if (!clip->joints[i].is_end_site && !strcmp(clip->joints[i].name, name)) return i;
    return -1;
}

static int find_end_site(const poise_clip *clip, int parent) {
    for (int i = 0; i < clip->njoints; i++)
        if (clip->joints[i].is_end_site && clip->joints[i].parent == parent) return i;
    return -1;
}

/* The body whose rest offsets are the clip's (metres); monitor points from the standard
 * proportions for its height, on the toes' floor depth. */
static int body_from_clip(const poise_clip *clip, poise_body *body, poise_error *err) {
    const double k = poise_unit_scale_m(clip->unit);
    poise_vec3 off[POISE_JOINT_COUNT], end[POISE_END_COUNT];
    int have_end[POISE_END_COUNT] = {0};
    for (int j = 1; j < POISE_JOINT_COUNT; j++) {
        int c = find_joint(clip, poise_joint_name(j));
        if (c < 0) return poise_error_set(err, "joint '%s' missing", poise_joint_name(j));
        const double *o = clip->joints[c].offset;
        off[j] = poise_v3(o[0] * k, o[1] * k, o[2] * k);
    }
    for (int e = 0; e < POISE_END_COUNT; e++) {
        int p = find_joint(clip, poise_joint_name(poise_end_site_parent(e)));
        int c = p >= 0 ? find_end_site(clip, p) : -1;
        if (c >= 0) {
            const double *o = clip->joints[c].offset;
            end[e] = poise_v3(o[0] * k, o[1] * k, o[2] * k);
            have_end[e] = 1;
        }
    }
    /* Height: floor (toe depth) to head top along the rest chains. */
    double toe_y = have_end[POISE_END_TOE_L] ? end[POISE_END_TOE_L].y : -0.04;
    double pelvis_y = -(off[POISE_HIP_L].y + off[POISE_KNEE_L].y + off[POISE_ANKLE_L].y + toe_y);
    double head_top = have_end[POISE_END_HEAD] ? end[POISE_END_HEAD].y : 0.2;
    double h = pelvis_y + off[POISE_ABDOMEN].y + off[POISE_CHEST].y + off[POISE_NECK].y +
               off[POISE_HEAD].y + head_top;
    if (poise_body_init(body, h, err)) return -1;
    for (int j = 1; j < POISE_JOINT_COUNT; j++)
        body->offset[j] = off[j];
    body->offset[POISE_PELVIS] = poise_v3(0, pelvis_y, 0);
    for (int e = 0; e < POISE_END_COUNT; e++)
        if (have_end[e]) body->end_offset[e] = end[e];
    for (int s = 0; s < 2; s++)
        for (int m = 0; m < POISE_MON_PER_FOOT; m++)
            body->monitor[s][m].y = toe_y;
    poise_body_update_mass(body);
    return 0;
}

static int load_clip(const char *path, loaded_clip *lc) {
    memset(lc, 0, sizeof *lc);
    poise_clip clip;
    poise_error err;
    if (poise_bvh_read(path, NULL, &clip, &err)) return cli_fail_err(&err);
    if (clip.nframes < 1) {
        poise_clip_free(&clip);
        return cli_fail("%s: the clip has no frames", path);
    }
    if (body_from_clip(&clip, &lc->body, &err)) {
        poise_clip_free(&clip);
        return cli_fail("%s: not a clip of the canonical rig (%s): bring it onto the canonical "
                        "body first (poise fit), then render the fitted clip",
                        path, err.message);
    }
    lc->poses = malloc(sizeof *lc->poses * clip.nframes);
    if (!lc->poses) {
        poise_clip_free(&clip);
        return cli_fail("%s: out of memory for %d frames", path, clip.nframes);
    }
    if (poise_canonical_poses(&clip, lc->poses, &err)) {
        free(lc->poses);
        lc->poses = NULL;
        poise_clip_free(&clip);
        return cli_fail("%s: not a clip of the canonical rig (%s): bring it onto the canonical "
                        "body first (poise fit)",
                        path, err.message);
    }
    lc->nframes = clip.nframes;
    lc->frame_time = clip.frame_time;
    poise_clip_free(&clip);
    return 0;
}

/* ---- overlays: COM dot and support polygon on the floor ---- */

#define MAX_OVERLAY 128

static int add_tri(poise_render_tri *t, int n, poise_vec3 a, poise_vec3 b, poise_vec3 c,
                   const uint8_t rgb[3]) {
    if (n >= MAX_OVERLAY) return n;
    t[n].v[0] = a, t[n].v[1] = b, t[n].v[2] = c;
    memcpy(t[n].rgb, rgb, 3);
    return n + 1;
}

static int make_overlays(const poise_body *body, const poise_pose *pose, poise_render_tri *t) {
    static const uint8_t red[3] = {220, 40, 40}, green[3] = {30, 170, 60};
    poise_fk fk;
    poise_fk_compute(body, pose, &fk);
    int n = 0;
    int contact[2];
    for (int s = 0; s < 2; s++) {
        double lowest = INFINITY;
        for (int m = 0; m < POISE_MON_PER_FOOT; m++)
            lowest = fmin(lowest, fk.monitor[s][m].y);
        contact[s] = lowest < 0.02;
    }
    poise_vec2 hull[8];
    int nh = poise_support_polygon(&fk, contact, hull);
    const double y = 0.003, half = 0.006; /* outline 12 mm wide, 3 mm above the floor */
    for (int i = 0; i < nh && nh >= 2; i++) {
        poise_vec2 p = hull[i], q = hull[(i + 1) % nh];
        double dx = q.x - p.x, dz = q.y - p.y, len = hypot(dx, dz);
        if (len < 1e-9) continue;
        double nx = -dz / len * half, nz = dx / len * half;
        poise_vec3 a = {p.x - nx, y, p.y - nz}, b = {p.x + nx, y, p.y + nz};
        poise_vec3 c = {q.x + nx, y, q.y + nz}, d = {q.x - nx, y, q.y - nz};
        n = add_tri(t, n, a, b, c, green);
        n = add_tri(t, n, a, c, d, green);
    }
    poise_vec3 com = poise_body_com(body, &fk);
    const int seg = 20;
    const double r = 0.03;
    for (int i = 0; i < seg; i++) {
        double a0 = 2 * POISE_PI * i / seg, a1 = 2 * POISE_PI * (i + 1) / seg;
        n = add_tri(t, n, poise_v3(com.x, y + 0.001, com.z),
                    poise_v3(com.x + r * cos(a0), y + 0.001, com.z + r * sin(a0)),
                    poise_v3(com.x + r * cos(a1), y + 0.001, com.z + r * sin(a1)), red);
    }
    return n;
}

/* ---- panels ---- */

typedef struct panel_ctx {
    poise_renderer *r;
    const render_args *a;
    const poise_camera *rig_cam; /* NULL: orbit camera */
    int w, h;
} panel_ctx;

static void orbit_camera(const panel_ctx *p, poise_vec3 target, poise_camera *cam) {
    /* 38 degrees vertically: a standing figure fills most of the panel at 3.5 m. */
    double f = 0.5 * p->h / tan(19 * POISE_DEG);
    poise_camera_init(cam, "preview", p->w, p->h, 2 * atan(0.5 * p->w / f));
    double az = p->a->az * POISE_DEG, el = p->a->el * POISE_DEG, d = p->a->dist;
    poise_vec3 eye = {target.x + d * cos(el) * sin(az), target.y + d * sin(el),
                      target.z + d * cos(el) * cos(az)};
    poise_camera_look_at(cam, eye, target, poise_v3(0, 1, 0));
}

/* Renders one pose into the panel at column `col` of an image `stride` bytes wide. */
static int draw_panel(const panel_ctx *p, const loaded_clip *lc, int frame, poise_vec3 target,
                      uint8_t *panel, uint8_t *image, int stride, int col, poise_error *err) {
    poise_camera cam;
    if (p->rig_cam)
        cam = *p->rig_cam;
    else
        orbit_camera(p, target, &cam);
    poise_render_tri tris[MAX_OVERLAY];
    int ntris = make_overlays(&lc->body, &lc->poses[frame], tris);
    poise_render_subframe sf = {&lc->body, &lc->poses[frame], NULL, 0, tris, ntris};
    if (poise_render_frame(p->r, &cam, &sf, 1, 0, panel, NULL, err)) return -1;
    for (int y = 0; y < p->h; y++) {
        uint8_t *dst = image + (size_t)y * stride + (size_t)col * p->w * 3;
        memcpy(dst, panel + (size_t)y * p->w * 3, (size_t)p->w * 3);
        if (col > 0) memset(dst, 40, 6); /* a 2-pixel separator between panels */
    }
    return 0;
}

static poise_vec3 pelvis_target(const poise_pose *pose) {
    return poise_v3(pose->root_pos.x, 0.9, pose->root_pos.z);
}

static poise_vec3 mean_target(const loaded_clip *lc, int a, int b) {
    poise_vec3 m = {0, 0, 0};
    for (int f = a; f <= b; f++)
        m = poise_v3_add(m, lc->poses[f].root_pos);
    m = poise_v3_scale(m, 1.0 / (b - a + 1));
    return poise_v3(m.x, 0.9, m.z);
}

static int ends_with(const char *s, const char *suffix) {
    size_t n = strlen(s), k = strlen(suffix);
    return n >= k && !strcmp(s + n - k, suffix);
}

int cmd_render(int argc, char **argv) {
    render_args a;
    int done;
    if (parse_args(argc, argv, &a, &done)) return 1;
    if (done) return 0;
    int video = ends_with(a.out, ".avi");
    if (!video && !ends_with(a.out, ".png"))
        return cli_fail("render: output '%s': expected a .png or .avi file", a.out);
    if (video && a.sheet) return cli_fail("render: --sheet makes a still: use -o OUT.png");

    poise_camera rig_cam;
    if (a.rig) {
        poise_rig rig;
        poise_error err;
        if (poise_rig_load(a.rig, &rig, &err)) return cli_fail_err(&err);
        if (a.cam_index >= rig.ncameras) {
            int n = rig.ncameras;
            poise_rig_free(&rig);
            return cli_fail("render: --camera-index %ld: %s has %d camera(s)", a.cam_index, a.rig,
                            n);
        }
        rig_cam = rig.cameras[a.cam_index];
        poise_rig_free(&rig);
        a.width = rig_cam.width, a.height = rig_cam.height;
    }

    loaded_clip clips[2];
    int nclips = a.compare ? 2 : 1;
    if (load_clip(a.clip, &clips[0])) return 1;
    if (a.compare && load_clip(a.compare, &clips[1])) {
        free(clips[0].poses);
        return 1;
    }
    int nframes = clips[0].nframes;
    if (nclips == 2 && clips[1].nframes < nframes) nframes = clips[1].nframes;
    long first = a.first < 0 ? 0 : a.first, last = a.last < 0 ? nframes - 1 : a.last;
    int rc = 1;
    uint8_t *image = NULL, *panel = NULL;
    poise_renderer *r = NULL;
    poise_video_writer *vw = NULL;
    poise_error err;
    if (first > last || last >= nframes) {
        cli_fail("render: --frames %ld:%ld outside the clip's frames 0:%d", first, last,
                 nframes - 1);
        goto out;
    }

    poise_render_options opt;
    poise_render_options_default(&opt);
    opt.channels = 3;
    opt.supersample = a.supersample ? (int)a.supersample : video ? 2 : 3;
    opt.capsule_sides = 32;
    opt.overlays_on_top = 1;
    if (poise_renderer_create(&opt, &r, &err)) {
        cli_fail_err(&err);
        goto out;
    }
    panel_ctx p = {r, &a, a.rig ? &rig_cam : NULL, (int)a.width, (int)a.height};
    int npanels = a.sheet ? (int)a.sheet * nclips : nclips;
    int stride = npanels * p.w * 3;
    image = malloc((size_t)stride * p.h);
    panel = malloc((size_t)p.w * p.h * 3);
    if (!image || !panel) {
        cli_fail("render: out of memory for a %dx%d image", npanels * p.w, p.h);
        goto out;
    }

    if (!video) {
        int n = a.sheet ? (int)a.sheet : 1;
        for (int i = 0; i < n; i++) {
            int f = n == 1 ? (int)first : (int)(first + (last - first) * i / (n - 1.0) + 0.5);
            for (int c = 0; c < nclips; c++) {
                poise_vec3 target =
                    a.sheet ? pelvis_target(&clips[c].poses[f]) : mean_target(&clips[c], f, f);
                if (draw_panel(&p, &clips[c], f, target, panel, image, stride, i * nclips + c,
                               &err)) {
                    cli_fail_err(&err);
                    goto out;
                }
            }
        }
        if (poise_image_save_rgb(a.out, npanels * p.w, p.h, stride, image, &err)) {
            cli_fail_err(&err);
            goto out;
        }
        rc = 0;
        goto out;
    }

    double fps = clips[0].frame_time > 0 ? 1.0 / clips[0].frame_time : 30;
    if (poise_video_writer_open(a.out, npanels * p.w, p.h, fps, 90, &vw, &err)) {
        cli_fail_err(&err);
        goto out;
    }
    poise_vec3 targets[2];
    for (int c = 0; c < nclips; c++)
        targets[c] = mean_target(&clips[c], (int)first, (int)last);
    for (long f = first; f <= last; f++) {
        for (int c = 0; c < nclips; c++)
            if (draw_panel(&p, &clips[c], (int)f, targets[c], panel, image, stride, c, &err)) {
                cli_fail_err(&err);
                goto out;
            }
        if (poise_video_writer_write_rgb(vw, image, stride, &err)) {
            cli_fail_err(&err);
            goto out;
        }
    }
    rc = poise_video_writer_close(vw, &err);
    vw = NULL;
    if (rc) cli_fail_err(&err);
out:
    poise_video_writer_abort(vw);
    poise_renderer_destroy(r);
    free(image);
    free(panel);
    for (int c = 0; c < nclips; c++)
        free(clips[c].poses);
    return rc;
}
