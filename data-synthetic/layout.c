/* Tag layouts: JSON I/O, the built-in suit, and seeded true placements. */
#include "layout.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "poise/json_loc.h"
#include "poise/atomic_file.h"
#include "poise/text_file.h"
#include "render.h"
#include "rng.h"

double poise_layout_backing(double size) {
    return 1.5 * size / 8.0;
}

poise_xform poise_layout_pose_from(poise_vec3 position, poise_vec3 normal, poise_vec3 up) {
    poise_vec3 n = poise_v3_normalize(normal);
    poise_vec3 u = poise_v3_sub(up, poise_v3_scale(n, poise_v3_dot(up, n)));
    if (poise_v3_norm(u) < 1e-9) { /* up parallel to the normal: any perpendicular */
        u = poise_v3_cross(n, fabs(n.x) < 0.9 ? poise_v3(1, 0, 0) : poise_v3(0, 1, 0));
    }
    u = poise_v3_normalize(u);
    poise_vec3 x = poise_v3_cross(u, n);    /* bitmap right */
    poise_vec3 y = poise_v3_scale(u, -1.0); /* bitmap down */
    poise_vec3 z = poise_v3_scale(n, -1.0); /* into the tag */
    poise_mat3 R = {{x.x, y.x, z.x, x.y, y.y, z.y, x.z, y.z, z.z}};
    poise_xform t = {poise_mat3_to_quat(R), position};
    return t;
}

poise_vec3 poise_layout_normal(poise_xform pose) {
    return poise_quat_rotate(pose.rot, poise_v3(0, 0, -1));
}

poise_vec3 poise_layout_up(poise_xform pose) {
    return poise_quat_rotate(pose.rot, poise_v3(0, -1, 0));
}

/* ---- memory ---- */

int poise_layout_alloc(poise_layout *l, int n, poise_error *err) {
    memset(l, 0, sizeof *l);
    snprintf(l->family, sizeof l->family, "tag36h11");
    if (n > 0) {
        l->tags = calloc((size_t)n, sizeof *l->tags);
        if (!l->tags) return poise_error_set(err, "layout: out of memory");
    }
    l->ntags = n;
    return 0;
}

int poise_layout_copy(poise_layout *dst, const poise_layout *src, poise_error *err) {
    if (poise_layout_alloc(dst, src->ntags, err)) return -1;
    memcpy(dst->family, src->family, sizeof dst->family);
    dst->has_body = src->has_body, dst->body_height_m = src->body_height_m;
    memcpy(dst->bone_m, src->bone_m, sizeof dst->bone_m);
    if (src->ntags) memcpy(dst->tags, src->tags, sizeof *src->tags * (size_t)src->ntags);
    return 0;
}

void poise_layout_free(poise_layout *l) {
    free(l->tags);
    memset(l, 0, sizeof *l);
}

int poise_layout_find(const poise_layout *l, int id) {
    for (int i = 0; i < l->ntags; i++)
        if (l->tags[i].id == id) return i;
    return -1;
}

/* ---- JSON ---- */

static const char *const layout_keys[] = {"family", "tags", "body", NULL};
static const char *const body_keys[] = {"height_m", "bones_m", NULL};

int poise_layout_body(const poise_layout *l, poise_body *body, poise_error *err) {
    if (!l->has_body) return poise_error_set(err, "the layout has no \"body\" (proportions)");
    if (poise_body_init(body, l->body_height_m, err)) return -1;
    for (int b = 0; b < POISE_BONE_COUNT; b++)
        if (l->bone_m[b] > 0 && poise_body_set_length(body, b, l->bone_m[b], err)) return -1;
    return 0;
}

void poise_layout_set_body(poise_layout *l, const poise_body *body) {
    l->has_body = 1, l->body_height_m = body->height;
    for (int b = 0; b < POISE_BONE_COUNT; b++)
        l->bone_m[b] = poise_body_length(body, b);
}

/* The optional "body" object of a fitted subject into l. */
static int parse_body(const poise_jdoc *doc, const json_t *root, poise_layout *l,
                      poise_error *err) {
    const json_t *body = NULL, *bones = NULL;
    if (poise_jr_object(doc, root, "body", 0, &body, err)) return -1;
    if (!body) return 0;
    if (poise_jr_keys(doc, body, "body", body_keys, err) ||
        poise_jr_number(doc, body, "height_m", 1, 0.5, 3.0, &l->body_height_m, err) ||
        poise_jr_object(doc, body, "bones_m", 1, &bones, err))
        return -1;
    const char *key;
    const json_t *value;
    json_object_foreach((json_t *)bones, key, value) {
        int bone = poise_bone_from_name(key);
        if (bone < 0)
            return poise_jdoc_fail(doc, poise_jdoc_key_at(doc, bones, key), err,
                                   "unknown bone '%s' (expected a canonical bone name: lumbar, "
                                   "spine, thorax, neck, head, clavicle_l, upper_arm_l, ...)",
                                   key);
        if (poise_jr_number(doc, bones, key, 1, 1e-3, 2.0, &l->bone_m[bone], err)) return -1;
    }
    l->has_body = 1;
    return 0;
}
static const char *const tag_keys[] = {"id", "segment", "size", "position", "normal", "up", NULL};

int poise_layout_parse(const char *text, size_t len, const char *name, poise_layout *out,
                       poise_error *err) {
    memset(out, 0, sizeof *out);
    poise_jdoc doc;
    if (poise_jdoc_parse(text, len, name, &doc, err)) return -1;
    poise_layout l;
    memset(&l, 0, sizeof l);
    const json_t *root = doc.root;
    const char *family = "tag36h11";
    json_t *tags = NULL;
    if (poise_jr_keys(&doc, root, "layout", layout_keys, err) ||
        poise_jr_string(&doc, root, "family", 0, &family, err))
        goto fail;
    if (strlen(family) >= sizeof l.family) {
        poise_jdoc_fail(&doc, poise_jdoc_value_at(&doc, root, "family"), err,
                        "family name '%s' is too long", family);
        goto fail;
    }
    /* AprilTag family names are letters and digits (tag36h11, tagStandard41h12);
     * anything else (quotes, backslashes: found by fuzz_layout) would also break
     * poise_layout_format's JSON */
    for (const char *c = family; *c; c++)
        if (!((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9') ||
              *c == '_' || *c == '-')) {
            poise_jdoc_fail(&doc, poise_jdoc_value_at(&doc, root, "family"), err,
                            "family name must be letters, digits, '_' or '-' (e.g. tag36h11)");
            goto fail;
        }
    tags = json_object_get(root, "tags");
    if (!json_is_array(tags)) {
        poise_jdoc_fail(&doc, tags ? poise_jdoc_value_at(&doc, root, "tags") : doc.containers[0].at,
                        err,
                        tags ? "'tags' must be an array of tag objects" : "missing key 'tags'");
        goto fail;
    }
    if (poise_layout_alloc(&l, (int)json_array_size(tags), err)) goto fail;
    snprintf(l.family, sizeof l.family, "%s", family);
    for (int i = 0; i < l.ntags; i++) {
        const json_t *t = json_array_get(tags, (size_t)i);
        poise_jpos at = poise_jdoc_index_at(&doc, tags, (size_t)i);
        if (!json_is_object(t)) {
            poise_jdoc_fail(&doc, at, err, "tags[%d] must be an object", i);
            goto fail;
        }
        long id = 0;
        const char *seg = NULL;
        double size = 0;
        poise_vec3 pos = {0, 0, 0}, normal = {0, 0, 1}, up = {0, 1, 0};
        if (poise_jr_keys(&doc, t, "tag", tag_keys, err) ||
            poise_jr_int(&doc, t, "id", 1, 0, 1000000, &id, err) ||
            poise_jr_string(&doc, t, "segment", 1, &seg, err) ||
            poise_jr_number(&doc, t, "size", 1, 1e-4, 10.0, &size, err) ||
            poise_jr_vec3(&doc, t, "position", 1, &pos, err) ||
            poise_jr_vec3(&doc, t, "normal", 1, &normal, err) ||
            poise_jr_vec3(&doc, t, "up", 1, &up, err))
            goto fail;
        int joint = poise_joint_from_name(seg);
        if (joint < 0) {
            poise_jdoc_fail(&doc, poise_jdoc_value_at(&doc, t, "segment"), err,
                            "unknown segment '%s' (expected a canonical joint name: pelvis, "
                            "abdomen, chest, neck, head, collar_l, shoulder_l, elbow_l, wrist_l, "
                            "..., hip_r, knee_r, ankle_r)",
                            seg);
            goto fail;
        }
        if (poise_v3_norm(normal) < 1e-9) {
            poise_jdoc_fail(&doc, poise_jdoc_value_at(&doc, t, "normal"), err,
                            "'normal' must not be zero");
            goto fail;
        }
        if (poise_layout_find(&l, (int)id) >= 0 && poise_layout_find(&l, (int)id) < i) {
            poise_jdoc_fail(&doc, poise_jdoc_value_at(&doc, t, "id"), err,
                            "tag id %ld appears twice", id);
            goto fail;
        }
        l.tags[i].id = (int)id;
        l.tags[i].joint = joint;
        l.tags[i].size = size;
        l.tags[i].pose = poise_layout_pose_from(pos, normal, up);
    }
    if (parse_body(&doc, root, &l, err)) goto fail;
    poise_jdoc_free(&doc);
    *out = l;
    return 0;
fail:
    poise_layout_free(&l);
    poise_jdoc_free(&doc);
    return -1;
}

int poise_layout_load(const char *path, poise_layout *layout, poise_error *err) {
    memset(layout, 0, sizeof *layout);
    char *buf;
    size_t len;
    if (poise_text_file_read(path, 0, &buf, &len, err)) return -1;
    int rc = poise_layout_parse(buf, len, path, layout, err);
    free(buf);
    return rc;
}

/* Appends printf text to a growing buffer; returns -1 when out of memory. */
typedef struct strbuf {
    char *s;
    size_t len, cap;
} strbuf;

static int sb_printf(strbuf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#include <stdarg.h>
static int sb_printf(strbuf *b, const char *fmt, ...) {
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(b->s ? b->s + b->len : NULL, b->s ? b->cap - b->len : 0, fmt, ap);
        va_end(ap);
        if (n < 0) return -1;
        if (b->s && b->len + (size_t)n < b->cap) {
            b->len += (size_t)n;
            return 0;
        }
        size_t cap = b->cap ? b->cap * 2 : 4096;
        while (cap < b->len + (size_t)n + 1)
            cap *= 2;
        char *s = realloc(b->s, cap);
        if (!s) return -1;
        b->s = s, b->cap = cap;
    }
}

/* Values rounded to 10 significant digits; "-0" printed as "0". */
static const char *num(char buf[32], double v) {
    snprintf(buf, 32, "%.10g", v);
    if (!strcmp(buf, "-0")) snprintf(buf, 32, "0");
    return buf;
}

char *poise_layout_format(const poise_layout *l, poise_error *err) {
    strbuf b = {NULL, 0, 0};
    int bad = sb_printf(&b, "{\n  \"family\": \"%s\",\n  \"tags\": [\n", l->family);
    for (int i = 0; i < l->ntags && !bad; i++) {
        const poise_layout_tag *t = &l->tags[i];
        poise_vec3 p = t->pose.pos, n = poise_layout_normal(t->pose), u = poise_layout_up(t->pose);
        char a[9][32], s[32];
        bad |= sb_printf(&b,
                         "    {\"id\": %d, \"segment\": \"%s\", \"size\": %s,\n"
                         "     \"position\": [%s, %s, %s],\n"
                         "     \"normal\": [%s, %s, %s],\n"
                         "     \"up\": [%s, %s, %s]}%s\n",
                         t->id, poise_joint_name(t->joint), num(s, t->size), num(a[0], p.x),
                         num(a[1], p.y), num(a[2], p.z), num(a[3], n.x), num(a[4], n.y),
                         num(a[5], n.z), num(a[6], u.x), num(a[7], u.y), num(a[8], u.z),
                         i + 1 < l->ntags ? "," : "");
    }
    bad |= sb_printf(&b, "  ]%s\n", l->has_body ? "," : "");
    if (l->has_body) {
        char h[32], v[32];
        bad |= sb_printf(&b, "  \"body\": {\"height_m\": %s, \"bones_m\": {",
                         num(h, l->body_height_m));
        int first = 1;
        for (int k = 0; k < POISE_BONE_COUNT && !bad; k++)
            if (l->bone_m[k] > 0) {
                bad |= sb_printf(&b, "%s\n    \"%s\": %s", first ? "" : ",", poise_bone_name(k),
                                 num(v, l->bone_m[k]));
                first = 0;
            }
        bad |= sb_printf(&b, "}}\n");
    }
    bad |= sb_printf(&b, "}\n");
    if (bad) {
        free(b.s);
        poise_error_set(err, "layout: out of memory");
        return NULL;
    }
    return b.s;
}

int poise_layout_save(const char *path, const poise_layout *l, poise_error *err) {
    char *text = poise_layout_format(l, err);
    if (!text) return -1;
    int rc = poise_atomic_write(path, text, strlen(text), err);
    free(text);
    return rc;
}

/* ---- capsule geometry ---- */

/* Distance from p to the capsule's axis segment minus its radius (joint frame). */
static double capsule_clearance(const poise_capsule *c, poise_vec3 p) {
    poise_vec3 ab = poise_v3_sub(c->b, c->a);
    double L2 = poise_v3_dot(ab, ab);
    double s = L2 > 0 ? poise_v3_dot(poise_v3_sub(p, c->a), ab) / L2 : 0;
    s = s < 0 ? 0 : s > 1 ? 1 : s;
    return poise_v3_dist(p, poise_v3_madd(c->a, ab, s)) - c->radius;
}

/* Capsules of one joint; returns the count. */
static int joint_capsules(const poise_capsule *all, int n, int joint, poise_capsule *out) {
    int m = 0;
    for (int i = 0; i < n; i++)
        if (all[i].joint == joint) out[m++] = all[i];
    return m;
}

/* Smallest clearance of a tag's backing outline (corners, edge midpoints, centre)
 * above a set of capsules. */
static double tag_clearance(const poise_capsule *caps, int n, poise_xform pose, double half) {
    double best = INFINITY;
    for (int i = -1; i <= 1; i++)
        for (int j = -1; j <= 1; j++) {
            poise_vec3 p = poise_xform_apply(pose, poise_v3(i * half, j * half, 0));
            for (int k = 0; k < n; k++) {
                double c = capsule_clearance(&caps[k], p);
                if (c < best) best = c;
            }
        }
    return best;
}

/* Moves the tag along its normal until its backing clears the capsules by
 * `standoff` (bisection; the clearance grows monotonically outward). */
static poise_xform lift_to_surface(const poise_capsule *caps, int n, poise_xform pose, double half,
                                   double standoff) {
    if (n == 0) return pose;
    poise_vec3 nrm = poise_layout_normal(pose);
    /* Inward by at most 2 cm (further, the plane could pass the axis and clear the
     * capsule on its far side), outward up to 30 cm. */
    double lo = -0.02, hi = 0.3;
    for (int it = 0; it < 60; it++) {
        double mid = 0.5 * (lo + hi);
        poise_xform p = pose;
        p.pos = poise_v3_madd(pose.pos, nrm, mid);
        if (tag_clearance(caps, n, p, half) < standoff)
            lo = mid;
        else
            hi = mid;
    }
    pose.pos = poise_v3_madd(pose.pos, nrm, hi);
    return pose;
}

/* Closest point on the capsule axis and the outward normal towards p. */
static void surface_normal_at(const poise_capsule *c, poise_vec3 p, poise_vec3 *normal) {
    poise_vec3 ab = poise_v3_sub(c->b, c->a);
    double L2 = poise_v3_dot(ab, ab);
    double s = L2 > 0 ? poise_v3_dot(poise_v3_sub(p, c->a), ab) / L2 : 0;
    s = s < 0 ? 0 : s > 1 ? 1 : s;
    *normal = poise_v3_normalize(poise_v3_sub(p, poise_v3_madd(c->a, ab, s)));
}

/* The capsule of a joint the closest to p (by clearance). */
static const poise_capsule *nearest_capsule(const poise_capsule *caps, int n, poise_vec3 p) {
    const poise_capsule *best = NULL;
    double bd = INFINITY;
    for (int i = 0; i < n; i++) {
        double d = capsule_clearance(&caps[i], p);
        if (d < bd) bd = d, best = &caps[i];
    }
    return best;
}

/* ---- the built-in suit ---- */

typedef struct suit_entry {
    int joint;
    double along;   /* 0..1 along the largest capsule of the joint, a -> b */
    poise_vec3 dir; /* outward direction in the joint frame (projected off the axis) */
    poise_vec3 up;  /* preferred bitmap-up direction */
    double size;    /* black square, metres */
    double tilt;    /* normal turned towards the axis end b, radians (0: on the surface) */
} suit_entry;

#define V(x, y, z)                                                                                 \
    { x, y, z }
static const suit_entry suit[] = {
    {POISE_PELVIS, 0.5, V(0, 0, 1), V(0, 1, 0), 0.12, 0},
    {POISE_PELVIS, 0.5, V(0, 0, -1), V(0, 1, 0), 0.12, 0},
    {POISE_ABDOMEN, 0.5, V(0, 0, 1), V(0, 1, 0), 0.10, 0},
    {POISE_CHEST, 0.5, V(0, 0, 1), V(0, 1, 0), 0.14, 0},
    {POISE_CHEST, 0.5, V(0, 0, -1), V(0, 1, 0), 0.14, 0},
    {POISE_HEAD, 0.45, V(0, 0, 1), V(0, 1, 0), 0.08, 0},
    {POISE_HEAD, 0.45, V(1, 0, 0), V(0, 1, 0), 0.08, 0},
    {POISE_HEAD, 0.45, V(-1, 0, 0), V(0, 1, 0), 0.08, 0},
    {POISE_SHOULDER_L, 0.45, V(1, 0, 0), V(0, 1, 0), 0.07, 0},
    {POISE_SHOULDER_L, 0.45, V(0, 0, 1), V(0, 1, 0), 0.07, 0},
    {POISE_SHOULDER_R, 0.45, V(-1, 0, 0), V(0, 1, 0), 0.07, 0},
    {POISE_SHOULDER_R, 0.45, V(0, 0, 1), V(0, 1, 0), 0.07, 0},
    {POISE_ELBOW_L, 0.5, V(1, 0, 0), V(0, 1, 0), 0.06, 0},
    {POISE_ELBOW_R, 0.5, V(-1, 0, 0), V(0, 1, 0), 0.06, 0},
    {POISE_WRIST_L, 0.4, V(1, 0, 0), V(0, 1, 0), 0.05, 0},
    {POISE_WRIST_R, 0.4, V(-1, 0, 0), V(0, 1, 0), 0.05, 0},
    /* Thighs: front high, front-lateral low (a purely lateral tag hides behind
     * the hanging arm from a side camera). */
    {POISE_HIP_L, 0.25, V(0, 0, 1), V(0, 1, 0), 0.10, 0},
    {POISE_HIP_L, 0.72, V(1, 0, 0.8), V(0, 1, 0), 0.10, 0},
    {POISE_HIP_R, 0.25, V(0, 0, 1), V(0, 1, 0), 0.10, 0},
    {POISE_HIP_R, 0.72, V(-1, 0, 0.8), V(0, 1, 0), 0.10, 0},
    /* Shins: front, large enough to decode from the far side of the room. */
    {POISE_KNEE_L, 0.3, V(0, 0, 1), V(0, 1, 0), 0.09, 0},
    {POISE_KNEE_R, 0.3, V(0, 0, 1), V(0, 1, 0), 0.09, 0},
    /* Feet: on the instep, forward of the shank and tilted 35 deg towards the
     * toe so a camera at head height sees it less obliquely; then (ids after the
     * rest, so older ids keep their place) a heel plate facing back. */
    {POISE_ANKLE_L, 0.62, V(0, 1, 0), V(0, 0, 1), 0.08, 35 * POISE_DEG},
    {POISE_ANKLE_R, 0.62, V(0, 1, 0), V(0, 0, 1), 0.08, 35 * POISE_DEG},
    {POISE_ANKLE_L, 0.0, V(0, 0, -1), V(0, 1, 0), 0.07, 0},
    {POISE_ANKLE_R, 0.0, V(0, 0, -1), V(0, 1, 0), 0.07, 0},
};
#undef V
#define SUIT_COUNT ((int)(sizeof suit / sizeof suit[0]))

int poise_layout_default(const poise_body *body, int first_id, double size_scale, poise_layout *out,
                         poise_error *err) {
    if (!(size_scale > 0.05 && size_scale < 5))
        return poise_error_set(err, "tag size scale %g is out of range (0.05, 5)", size_scale);
    poise_capsule all[POISE_CAPSULE_MAX], caps[POISE_CAPSULE_MAX];
    int nall = poise_body_capsules(body, all);
    if (poise_layout_alloc(out, SUIT_COUNT, err)) return -1;
    for (int i = 0; i < SUIT_COUNT; i++) {
        const suit_entry *e = &suit[i];
        int n = joint_capsules(all, nall, e->joint, caps);
        poise_layout_tag *t = &out->tags[i];
        t->id = first_id + i;
        t->joint = e->joint;
        t->size = e->size * size_scale;
        if (n == 0) { /* no geometry for this joint: a tag at the joint origin */
            t->pose = poise_layout_pose_from(poise_v3(0, 0, 0), e->dir, e->up);
            continue;
        }
        int big = 0;
        for (int k = 1; k < n; k++)
            if (caps[k].radius > caps[big].radius) big = k;
        const poise_capsule *c = &caps[big];
        poise_vec3 axis = poise_v3_normalize(poise_v3_sub(c->b, c->a));
        poise_vec3 d = poise_v3_sub(e->dir, poise_v3_scale(axis, poise_v3_dot(e->dir, axis)));
        if (poise_v3_norm(d) < 1e-6) d = e->dir; /* direction along the axis: the end cap */
        d = poise_v3_normalize(d);
        poise_vec3 centre = poise_v3_madd(poise_v3_lerp(c->a, c->b, e->along), d, c->radius);
        if (e->tilt != 0)
            d = poise_v3_normalize(
                poise_v3_add(poise_v3_scale(d, cos(e->tilt)), poise_v3_scale(axis, sin(e->tilt))));
        poise_xform pose = poise_layout_pose_from(centre, d, e->up);
        double half = 0.5 * t->size + poise_layout_backing(t->size);
        t->pose = lift_to_surface(caps, n, pose, half, 0.002);
    }
    return 0;
}

/* ---- true placements ---- */

void poise_perturb_options_default(poise_perturb_options *opt) {
    opt->position_sigma = 0.015;
    opt->roll_sigma = 4.0 * POISE_DEG;
    opt->tilt_sigma = 2.0 * POISE_DEG;
    opt->standoff = 0.002;
}

int poise_layout_perturb(const poise_layout *nominal, const poise_body *body, uint64_t seed,
                         const poise_perturb_options *opt, poise_layout *out, poise_error *err) {
    poise_perturb_options def;
    if (!opt) poise_perturb_options_default(&def), opt = &def;
    if (poise_layout_copy(out, nominal, err)) return -1;
    poise_capsule all[POISE_CAPSULE_MAX], caps[POISE_CAPSULE_MAX];
    int nall = poise_body_capsules(body, all);
    for (int i = 0; i < out->ntags; i++) {
        poise_layout_tag *t = &out->tags[i];
        /* One stream per tag id: a tag's truth does not depend on the others. */
        poise_rng rng = poise_rng_derive(seed, 0x7A6100000000ull + (uint64_t)t->id);
        double sx = opt->position_sigma * poise_rng_normal(&rng);
        double sy = opt->position_sigma * poise_rng_normal(&rng);
        double roll = opt->roll_sigma * poise_rng_normal(&rng);
        double tx = opt->tilt_sigma * poise_rng_normal(&rng);
        double ty = opt->tilt_sigma * poise_rng_normal(&rng);
        int n = joint_capsules(all, nall, t->joint, caps);
        poise_xform pose = t->pose;
        /* Shift in the tag plane, then follow the surface: turn the tag by the turn
         * of the capsule's normal from the nominal point to the new one, keeping the
         * up direction. A tag the layout sets at an angle to its surface (the foot
         * tags, 35 degrees up the instep) keeps that angle; replacing its normal
         * with the surface's dropped it (true foot tags 33-36 degrees off nominal). */
        poise_vec3 p = poise_xform_apply(pose, poise_v3(sx, sy, 0));
        poise_vec3 up = poise_layout_up(pose), normal = poise_layout_normal(pose);
        const poise_capsule *c0 = nearest_capsule(caps, n, pose.pos);
        const poise_capsule *c = nearest_capsule(caps, n, p);
        if (c0 && c) {
            poise_vec3 n0, n1;
            surface_normal_at(c0, pose.pos, &n0);
            surface_normal_at(c, p, &n1);
            normal = poise_quat_rotate(poise_quat_from_to(n0, n1), normal);
        }
        pose = poise_layout_pose_from(p, normal, up);
        /* Roll about the normal (tag z) and tilt about the tag's x and y. */
        poise_quat d =
            poise_quat_mul(poise_quat_about(2, roll),
                           poise_quat_mul(poise_quat_about(0, tx), poise_quat_about(1, ty)));
        pose.rot = poise_quat_normalize(poise_quat_mul(pose.rot, d));
        double half = 0.5 * t->size + poise_layout_backing(t->size);
        t->pose = lift_to_surface(caps, n, pose, half, opt->standoff);
    }
    return 0;
}
