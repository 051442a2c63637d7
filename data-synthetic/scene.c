/* Scene files (see scene.h for the schema). */
#define _POSIX_C_SOURCE 200809L
#include "scene.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "canonical_motion.h"
#include "poise/json_loc.h"
#include "poise/text_file.h"

static const char *const scene_keys[] = {"name",   "seed",        "fps",  "frames",
                                         "body",   "motion",      "tags", "cameras",
                                         "render", "calibration", NULL};
static const char *const body_keys[] = {"height", "bones", "scale", NULL};
static const char *const seg_keys[] = {"type",   "duration",  "amplitude", "side",
                                       "length", "angle_deg", NULL};
static const char *const bvh_keys[] = {"type", "file", NULL};
static const char *const tags_keys[] = {"layout", "first_id", "size_scale", "perturb", NULL};
static const char *const perturb_keys[] = {"position", "roll_deg", "tilt_deg", NULL};
static const char *const camera_keys[] = {"name",    "width", "height",   "fx",   "fy",
                                          "cx",      "cy",    "hfov_deg", "dist", "position",
                                          "look_at", "up",    NULL};
static const char *const render_keys[] = {"supersample", "noise", "blur_subframes", "shutter",
                                          "quality",     "floor", "gain",           NULL};
static const char *const calib_keys[] = {"enabled", "frames", "board", "floor_board", NULL};

/* dir/rel unless rel is absolute. */
static char *resolve(const char *scene_path, const char *rel) {
    if (rel[0] == '/') return strdup(rel);
    const char *slash = strrchr(scene_path, '/');
    size_t dl = slash ? (size_t)(slash - scene_path + 1) : 0;
    char *s = malloc(dl + strlen(rel) + 1);
    if (!s) return NULL;
    memcpy(s, scene_path, dl);
    strcpy(s + dl, rel);
    return s;
}

static int parse_body(const poise_jdoc *doc, const json_t *o, poise_body *body, poise_error *err) {
    double h = 1.75;
    if (poise_jr_keys(doc, o, "body", body_keys, err) ||
        poise_jr_number(doc, o, "height", 0, 0.5, 2.5, &h, err))
        return -1;
    if (poise_body_init(body, h, err)) return -1;
    static const char *const which[2] = {"bones", "scale"};
    for (int w = 0; w < 2; w++) {
        const json_t *m;
        if (poise_jr_object(doc, o, which[w], 0, &m, err)) return -1;
        if (!m) continue;
        const char *key;
        json_t *v;
        json_object_foreach((json_t *)m, key, v) {
            int bone = poise_bone_from_name(key);
            if (bone < 0)
                return poise_jdoc_fail(
                    doc, poise_jdoc_key_at(doc, m, key), err,
                    "unknown bone '%s' in body.%s (expected a canonical bone: "
                    "lumbar, spine, thorax, neck, head, clavicle_l, upper_arm_l, "
                    "forearm_l, hand_l, pelvis_l, thigh_l, shank_l, foot_l, ...)",
                    key, which[w]);
            double x = 0;
            if (w == 0 ? poise_jr_number(doc, m, key, 1, 0.01, 1.5, &x, err)
                       : poise_jr_number(doc, m, key, 1, 0.5, 2.0, &x, err))
                return -1;
            double len = w == 0 ? x : x * poise_body_length(body, bone);
            if (poise_body_set_length(body, bone, len, err))
                return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, m, key), err, "%s",
                                       err ? err->message : "bad length");
        }
    }
    return 0;
}

static int parse_segment(const poise_jdoc *doc, const json_t *o, poise_motion_segment *g,
                         poise_error *err) {
    if (!json_is_object(o))
        return poise_jdoc_fail(doc, poise_jdoc_at(doc, o), err,
                               "a motion segment must be an object");
    const char *type = NULL;
    if (poise_jr_string(doc, o, "type", 1, &type, err)) return -1;
    int kind = poise_motion_kind_from_name(type);
    if (kind < 0)
        return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, o, "type"), err,
                               "unknown motion type '%s' (expected idle, reach, crouch, step, "
                               "turn, rom or bvh)",
                               type);
    poise_motion_segment_default(g, kind);
    double angle = g->angle / POISE_DEG;
    const char *side = NULL;
    if (poise_jr_keys(doc, o, "motion segment", seg_keys, err) ||
        poise_jr_number(doc, o, "duration", 0, 0.1, 3600, &g->duration, err) ||
        poise_jr_number(doc, o, "amplitude", 0, 0, 2, &g->amplitude, err) ||
        poise_jr_number(doc, o, "length", 0, 0, 0.6, &g->length, err) ||
        poise_jr_number(doc, o, "angle_deg", 0, -120, 120, &angle, err) ||
        poise_jr_string(doc, o, "side", 0, &side, err))
        return -1;
    g->angle = angle * POISE_DEG;
    if (side) {
        if (!strcmp(side, "left"))
            g->side = POISE_LEFT;
        else if (!strcmp(side, "right"))
            g->side = POISE_RIGHT;
        else
            return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, o, "side"), err,
                                   "'side' must be \"left\" or \"right\", not \"%s\"", side);
    }
    return 0;
}

static int parse_motion(const poise_jdoc *doc, const json_t *root, const char *path, poise_scene *s,
                        poise_error *err) {
    json_t *m = json_object_get(root, "motion");
    if (!m)
        return poise_jdoc_fail(doc, poise_jdoc_at(doc, root), err,
                               "missing key 'motion' (a list of segments such as [{\"type\": "
                               "\"idle\"}], or {\"type\": \"bvh\", \"file\": ...})");
    if (json_is_object(m)) {
        const char *type = NULL;
        if (poise_jr_string(doc, m, "type", 1, &type, err)) return -1;
        if (!strcmp(type, "bvh")) {
            const char *file = NULL;
            if (poise_jr_keys(doc, m, "motion", bvh_keys, err) ||
                poise_jr_string(doc, m, "file", 1, &file, err))
                return -1;
            char *full = resolve(path, file);
            if (!full) return poise_error_set(err, "out of memory");
            int rc = poise_canonical_motion_load(full, &s->body, &s->motion, err);
            free(full);
            if (rc)
                return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, m, "file"), err, "%s",
                                       err ? err->message : "cannot read the BVH motion");
            return 0;
        }
        s->motion.segments = calloc(1, sizeof *s->motion.segments);
        if (!s->motion.segments) return poise_error_set(err, "out of memory");
        s->motion.nsegments = 1;
        return parse_segment(doc, m, &s->motion.segments[0], err);
    }
    if (!json_is_array(m) || json_array_size(m) == 0)
        return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, root, "motion"), err,
                               "'motion' must be a non-empty array of segments or an object");
    int n = (int)json_array_size(m);
    s->motion.segments = calloc((size_t)n, sizeof *s->motion.segments);
    if (!s->motion.segments) return poise_error_set(err, "out of memory");
    s->motion.nsegments = n;
    for (int i = 0; i < n; i++) {
        const json_t *e = json_array_get(m, (size_t)i);
        if (!json_is_object(e))
            return poise_jdoc_fail(doc, poise_jdoc_index_at(doc, m, (size_t)i), err,
                                   "motion[%d] must be an object", i);
        if (parse_segment(doc, e, &s->motion.segments[i], err)) return -1;
    }
    return 0;
}

static int parse_tags(const poise_jdoc *doc, const json_t *o, const char *path, poise_scene *s,
                      poise_error *err) {
    const char *layout = "default";
    long first = 0;
    const json_t *pt;
    if (poise_jr_keys(doc, o, "tags", tags_keys, err) ||
        poise_jr_string(doc, o, "layout", 0, &layout, err) ||
        poise_jr_int(doc, o, "first_id", 0, 0, 586 - 24, &first, err) ||
        poise_jr_number(doc, o, "size_scale", 0, 0.1, 4.0, &s->size_scale, err) ||
        poise_jr_object(doc, o, "perturb", 0, &pt, err))
        return -1;
    s->first_id = (int)first;
    if (strcmp(layout, "default")) {
        s->layout_path = resolve(path, layout);
        if (!s->layout_path) return poise_error_set(err, "out of memory");
    }
    if (pt) {
        double roll = s->perturb.roll_sigma / POISE_DEG, tilt = s->perturb.tilt_sigma / POISE_DEG;
        if (poise_jr_keys(doc, pt, "tags.perturb", perturb_keys, err) ||
            poise_jr_number(doc, pt, "position", 0, 0, 0.1, &s->perturb.position_sigma, err) ||
            poise_jr_number(doc, pt, "roll_deg", 0, 0, 45, &roll, err) ||
            poise_jr_number(doc, pt, "tilt_deg", 0, 0, 20, &tilt, err))
            return -1;
        s->perturb.roll_sigma = roll * POISE_DEG, s->perturb.tilt_sigma = tilt * POISE_DEG;
    }
    return 0;
}

static int parse_camera(const poise_jdoc *doc, const json_t *o, int index, const poise_body *body,
                        poise_camera *cam, poise_error *err) {
    poise_jpos at = poise_jdoc_at(doc, o);
    const char *name = NULL;
    long w = 0, h = 0;
    if (poise_jr_keys(doc, o, "camera", camera_keys, err) ||
        poise_jr_string(doc, o, "name", 0, &name, err) ||
        poise_jr_int(doc, o, "width", 1, 16, 16384, &w, err) ||
        poise_jr_int(doc, o, "height", 1, 16, 16384, &h, err))
        return -1;
    char defname[32];
    snprintf(defname, sizeof defname, "cam%d", index);
    if (!name) name = defname;
    if (strlen(name) >= POISE_CAMERA_NAME_MAX)
        return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, o, "name"), err, "name is too long");
    double hfov = 0;
    if (poise_jr_number(doc, o, "hfov_deg", 0, 1, 179, &hfov, err)) return -1;
    poise_camera_init(cam, name, (int)w, (int)h, hfov > 0 ? hfov * POISE_DEG : 1.0);
    int has_fx = json_object_get(o, "fx") != NULL, has_fy = json_object_get(o, "fy") != NULL;
    if (!has_fx && hfov <= 0)
        return poise_jdoc_fail(doc, at, err, "camera needs 'fx' (and 'fy') or 'hfov_deg'");
    if (has_fx && hfov > 0)
        return poise_jdoc_fail(doc, poise_jdoc_key_at(doc, o, "hfov_deg"), err,
                               "give either 'fx'/'fy' or 'hfov_deg', not both");
    if (poise_jr_number(doc, o, "fx", 0, 1e-3, 1e7, &cam->fx, err)) return -1;
    cam->fy = cam->fx;
    poise_vec3 pos = {0, 1.5, 3}, look = {0, 0.9 * body->height, 0}, up = {0, 1, 0};
    if ((has_fy && poise_jr_number(doc, o, "fy", 1, 1e-3, 1e7, &cam->fy, err)) ||
        poise_jr_number(doc, o, "cx", 0, -1e6, 1e6, &cam->cx, err) ||
        poise_jr_number(doc, o, "cy", 0, -1e6, 1e6, &cam->cy, err) ||
        poise_jr_numbers(doc, o, "dist", 0, 5, cam->dist, err) ||
        poise_jr_vec3(doc, o, "position", 1, &pos, err) ||
        poise_jr_vec3(doc, o, "look_at", 0, &look, err) || poise_jr_vec3(doc, o, "up", 0, &up, err))
        return -1;
    poise_vec3 view = poise_v3_sub(look, pos);
    if (poise_v3_norm(view) < 1e-6)
        return poise_jdoc_fail(doc, poise_jdoc_value_at(doc, o, "look_at"), err,
                               "camera '%s': look_at equals position", name);
    if (poise_v3_norm(poise_v3_cross(poise_v3_normalize(view), poise_v3_normalize(up))) < 1e-6)
        return poise_jdoc_fail(doc,
                               json_object_get(o, "up") ? poise_jdoc_value_at(doc, o, "up") : at,
                               err, "camera '%s': 'up' is parallel to the view direction", name);
    poise_camera_look_at(cam, pos, look, up);
    poise_error verr;
    if (poise_camera_validate(cam, &verr))
        return poise_jdoc_fail(doc, at, err, "camera '%s' is impossible: %s", name, verr.message);
    /* The performer must be in view: standing centre in front and inside the image. */
    poise_vec3 centre = {0, 0.5 * body->height, 0};
    double px[2];
    if (poise_camera_project(cam, centre, px, NULL) || px[0] < -0.5 || px[1] < -0.5 ||
        px[0] > cam->width - 0.5 || px[1] > cam->height - 0.5)
        return poise_jdoc_fail(doc, at, err,
                               "camera '%s' is impossible: the performer (0, %.2f, 0) is not in "
                               "its view (behind the camera or outside the %dx%d image)",
                               name, centre.y, cam->width, cam->height);
    return 0;
}

static int parse_render(const poise_jdoc *doc, const json_t *o, poise_scene_render *r,
                        poise_error *err) {
    long ss = r->supersample, blur = r->blur_subframes, q = r->quality;
    if (poise_jr_keys(doc, o, "render", render_keys, err) ||
        poise_jr_int(doc, o, "supersample", 0, 1, 8, &ss, err) ||
        poise_jr_number(doc, o, "noise", 0, 0, 50, &r->noise, err) ||
        poise_jr_int(doc, o, "blur_subframes", 0, 1, 33, &blur, err) ||
        poise_jr_number(doc, o, "shutter", 0, 0, 1, &r->shutter, err) ||
        poise_jr_int(doc, o, "quality", 0, 1, 100, &q, err) ||
        poise_jr_bool(doc, o, "floor", 0, &r->floor, err) ||
        poise_jr_number(doc, o, "gain", 0, 0.05, 10, &r->gain, err))
        return -1;
    r->supersample = (int)ss, r->blur_subframes = (int)blur, r->quality = (int)q;
    return 0;
}

static int parse_calibration(const poise_jdoc *doc, const json_t *o, const char *path,
                             poise_scene_calibration *c, poise_error *err) {
    long frames = c->frames;
    const char *board = NULL, *floor = NULL;
    if (poise_jr_keys(doc, o, "calibration", calib_keys, err) ||
        poise_jr_bool(doc, o, "enabled", 0, &c->enabled, err) ||
        poise_jr_int(doc, o, "frames", 0, 4, 1000, &frames, err) ||
        poise_jr_string(doc, o, "board", 0, &board, err) ||
        poise_jr_string(doc, o, "floor_board", 0, &floor, err))
        return -1;
    c->frames = (int)frames;
    if (board && !(c->board = resolve(path, board))) return poise_error_set(err, "out of memory");
    if (floor && !(c->floor_board = resolve(path, floor)))
        return poise_error_set(err, "out of memory");
    return 0;
}

static void defaults(poise_scene *s) {
    memset(s, 0, sizeof *s);
    s->seed = 1;
    s->fps = 30;
    s->size_scale = 1.0;
    poise_perturb_options_default(&s->perturb);
    s->render.supersample = 2;
    s->render.blur_subframes = 1;
    s->render.shutter = 0.5;
    s->render.quality = 95;
    s->render.floor = 1;
    s->render.gain = 1.0;
    s->calibration.enabled = 1;
    s->calibration.frames = 40;
}

int poise_scene_parse(const char *text, size_t len, const char *name, poise_scene *s,
                      poise_error *err) {
    defaults(s);
    poise_jdoc doc;
    if (poise_jdoc_parse(text, len, name, &doc, err)) return -1;
    const json_t *root = doc.root, *o;
    const char *sname = NULL;
    long seed = 1, frames = 0;
    if (!(s->path = strdup(name))) goto oom;
    if (poise_jr_keys(&doc, root, "scene", scene_keys, err) ||
        poise_jr_string(&doc, root, "name", 0, &sname, err) ||
        poise_jr_int(&doc, root, "seed", 0, 0, 2147483647L, &seed, err) ||
        poise_jr_number(&doc, root, "fps", 0, 1, 1000, &s->fps, err) ||
        poise_jr_int(&doc, root, "frames", 0, 1, 1000000, &frames, err))
        goto fail;
    s->seed = (uint64_t)seed, s->frames = (int)frames;
    if (sname) {
        snprintf(s->name, sizeof s->name, "%s", sname);
    } else {
        const char *base = strrchr(name, '/');
        snprintf(s->name, sizeof s->name, "%s", base ? base + 1 : name);
        char *dot = strrchr(s->name, '.');
        if (dot) *dot = '\0';
    }
    if (poise_jr_object(&doc, root, "body", 0, &o, err)) goto fail;
    if (o ? parse_body(&doc, o, &s->body, err) : poise_body_init(&s->body, 1.75, err)) goto fail;
    if (parse_motion(&doc, root, name, s, err)) goto fail;
    if (poise_jr_object(&doc, root, "tags", 0, &o, err) || (o && parse_tags(&doc, o, name, s, err)))
        goto fail;
    json_t *cams = json_object_get(root, "cameras");
    if (!cams) {
        poise_jdoc_fail(&doc, poise_jdoc_at(&doc, root), err, "missing key 'cameras'");
        goto fail;
    }
    if (!json_is_array(cams) || json_array_size(cams) < 1 || json_array_size(cams) > 16) {
        poise_jdoc_fail(&doc, poise_jdoc_value_at(&doc, root, "cameras"), err,
                        "'cameras' must be an array of 1 to 16 camera objects");
        goto fail;
    }
    if (poise_rig_alloc(&s->rig, (int)json_array_size(cams), err)) goto fail;
    for (int i = 0; i < s->rig.ncameras; i++) {
        const json_t *c = json_array_get(cams, (size_t)i);
        if (!json_is_object(c)) {
            poise_jdoc_fail(&doc, poise_jdoc_index_at(&doc, cams, (size_t)i), err,
                            "cameras[%d] must be an object", i);
            goto fail;
        }
        if (parse_camera(&doc, c, i, &s->body, &s->rig.cameras[i], err)) goto fail;
        for (int j = 0; j < i; j++)
            if (!strcmp(s->rig.cameras[j].name, s->rig.cameras[i].name)) {
                poise_jdoc_fail(&doc, poise_jdoc_at(&doc, c), err, "camera name '%s' is used twice",
                                s->rig.cameras[i].name);
                goto fail;
            }
    }
    if (poise_jr_object(&doc, root, "render", 0, &o, err) ||
        (o && parse_render(&doc, o, &s->render, err)))
        goto fail;
    if (poise_jr_object(&doc, root, "calibration", 0, &o, err) ||
        (o && parse_calibration(&doc, o, name, &s->calibration, err)))
        goto fail;
    poise_jdoc_free(&doc);
    return 0;
oom:
    poise_error_set(err, "%s: out of memory", name);
fail:
    poise_jdoc_free(&doc);
    poise_scene_free(s);
    return -1;
}

int poise_scene_load(const char *path, poise_scene *s, poise_error *err) {
    memset(s, 0, sizeof *s);
    char *buf;
    size_t len;
    if (poise_text_file_read(path, 0, &buf, &len, err)) return -1;
    int rc = poise_scene_parse(buf, len, path, s, err);
    free(buf);
    return rc;
}

void poise_scene_free(poise_scene *s) {
    free(s->path);
    free(s->layout_path);
    free(s->calibration.board);
    free(s->calibration.floor_board);
    poise_motion_free(&s->motion);
    poise_rig_free(&s->rig);
    memset(s, 0, sizeof *s);
}

int poise_scene_frame_count(const poise_scene *s) {
    if (s->frames > 0) return s->frames;
    int n = (int)floor(poise_motion_duration(&s->motion) * s->fps + 1e-9) + 1;
    return n < 1 ? 1 : n;
}
