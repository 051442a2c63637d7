/* Tag layouts: which AprilTag sits on which body segment, where, and how big.
 *
 * A layout maps tag ids to a canonical joint (the joint whose frame carries the
 * segment, poise/body.h: "chest" carries the thorax, "shoulder_l" the left upper
 * arm, "ankle_r" the right foot) with a placement in that joint's frame. The same
 * JSON format serves the nominal layout a user writes (layout.json: where the tags
 * were meant to go) and the true, perturbed placements of a synthetic subject
 * (placements_true.json):
 *
 *   {
 *     "family": "tag36h11",
 *     "tags": [
 *       {"id": 3, "segment": "chest", "size": 0.14,
 *        "position": [0.0, 0.10, 0.13],
 *        "normal": [0, 0, 1],
 *        "up": [0, 1, 0]},
 *       ...
 *     ]
 *   }
 *
 * - family: AprilTag family name (default "tag36h11").
 * - id: code index in the family, unique in the file.
 * - segment: canonical joint name (poise_joint_name) whose frame carries the tag.
 * - size: side of the tag's black square, metres (> 0).
 * - position: tag centre in the joint frame, metres. In the rest pose joint frames
 *   are aligned with the world (Y up, +Z the body's front, +X its left).
 * - normal: direction the printed face looks (outward from the body), joint frame;
 *   normalised on reading.
 * - up: direction from the tag centre towards the top edge of the printed bitmap,
 *   joint frame; made orthogonal to normal on reading (Gram-Schmidt).
 * Tag frame (the renderer's and apriltag's estimate_tag_pose frame): origin at
 * the centre, +x = bitmap right = up x normal, +y = bitmap down = -up, +z = into
 * the tag = -normal. Unknown keys are errors with line and column.
 *
 * A fitted subject (poise fit --save-subject) is a layout of the calibrated
 * placements with one more key, the calibrated proportions:
 *
 *     "body": {"height_m": 1.684, "bones_m": {"lumbar": 0.0695, ...}}
 *
 * - height_m: the standing height the body's uncalibrated proportions scale
 *   with (poise_body_init), metres in [0.5, 3].
 * - bones_m: bone lengths by poise_bone_name, metres in (0, 2]; bones not named
 *   keep height_m's defaults. */
#ifndef POISE_LAYOUT_H
#define POISE_LAYOUT_H

#include <stdint.h>

#include "poise/body.h"
#include "poise/error.h"
#include "poise/math.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct poise_layout_tag {
    int id;           /* code index in the family */
    int joint;        /* poise_joint carrying the tag */
    double size;      /* black square side, metres */
    poise_xform pose; /* tag frame -> joint frame */
} poise_layout_tag;

typedef struct poise_layout {
    char family[32]; /* "tag36h11" */
    int ntags;
    poise_layout_tag *tags; /* owned; free with poise_layout_free */
    /* The optional "body" (a fitted subject): has_body set when present;
     * bone_m[b] is 0 for a bone the file does not name. */
    int has_body;
    double body_height_m;
    double bone_m[POISE_BONE_COUNT];
} poise_layout;

/* The subject's body: poise_body_init at body_height_m, then every named bone
 * set to its length. Fails when the layout has no "body". */
int poise_layout_body(const poise_layout *layout, poise_body *body, poise_error *err);
/* Stores a body as the layout's "body": its height and all its bone lengths. */
void poise_layout_set_body(poise_layout *layout, const poise_body *body);

/* Tag pose from a centre, a face normal and an up direction (joint frame); see
 * the tag frame above. normal and up need not be unit or orthogonal; up must not
 * be parallel to normal (then an arbitrary perpendicular is used). */
poise_xform poise_layout_pose_from(poise_vec3 position, poise_vec3 normal, poise_vec3 up);
/* The face normal (-z) and up (-y) of a tag pose, joint frame, unit vectors. */
poise_vec3 poise_layout_normal(poise_xform pose);
poise_vec3 poise_layout_up(poise_xform pose);

/* Reads a layout file. On failure err is "<path>:<line>:<col>: <what>" (unknown
 * keys, wrong types, unknown segment names, duplicate ids, size <= 0, a normal of
 * zero length). *layout is empty on failure. */
int poise_layout_load(const char *path, poise_layout *layout, poise_error *err);
/* Same from memory; name is used in messages. */
int poise_layout_parse(const char *text, size_t len, const char *name, poise_layout *layout,
                       poise_error *err);
/* Serialises a layout in the format above (sorted as stored, 10 significant
 * digits, fixed key order). Returns a malloc'ed NUL-terminated string, or NULL
 * (err set) when out of memory. Parsing the text gives back placements equal to
 * the text's values: callers that need exact truth use the re-parsed layout. */
char *poise_layout_format(const poise_layout *layout, poise_error *err);
/* Writes poise_layout_format's text atomically. */
int poise_layout_save(const char *path, const poise_layout *layout, poise_error *err);

int poise_layout_alloc(poise_layout *layout, int ntags, poise_error *err);
int poise_layout_copy(poise_layout *dst, const poise_layout *src, poise_error *err);
void poise_layout_free(poise_layout *layout);
/* Index of the tag with this id, or -1. */
int poise_layout_find(const poise_layout *layout, int id);

/* The built-in 24-tag suit on a body, sized for full-body views at 2-4 m:
 * pelvis front/back, abdomen front, chest front/back, head front/left/right,
 * upper arms outer and front, forearms, hands and thighs (front and outer),
 * shanks (front) and feet (top). Each tag lies on the renderer's capsule of its
 * segment (data-synthetic/render.h: poise_body_capsules), tangent to the surface
 * with its backing clear of the capsule by 2 mm. Ids first_id .. first_id + 23;
 * sizes scaled by size_scale (1 = 0.05-0.14 m black squares). */
int poise_layout_default(const poise_body *body, int first_id, double size_scale,
                         poise_layout *layout, poise_error *err);

/* How true placements differ from the nominal ones. */
typedef struct poise_perturb_options {
    double position_sigma; /* tangential shift per axis, metres (default 0.015) */
    double roll_sigma;     /* rotation about the normal, radians (default 4 deg) */
    double tilt_sigma;     /* rotation about the in-plane axes, radians (default 2 deg) */
    double standoff;       /* backing clearance above the capsule, metres (default 0.002) */
} poise_perturb_options;

void poise_perturb_options_default(poise_perturb_options *opt);

/* True placements: each nominal tag shifted along the body surface (the capsules
 * of its joint) by a seeded Gaussian amount, re-aligned to the surface normal
 * there, rolled and tilted by seeded Gaussian angles, and lifted so its backing
 * (poise_layout_backing) clears every capsule of its joint by opt->standoff. Tags on joints without
 * capsules are only rotated and shifted in their plane. Deterministic in (nominal, body, seed,
 * opt). */
int poise_layout_perturb(const poise_layout *nominal, const poise_body *body, uint64_t seed,
                         const poise_perturb_options *opt, poise_layout *out, poise_error *err);

/* White border of a synthetic tag beyond its black square on each side, metres:
 * 1.5 code cells (size / 8 for tag36h11's 8-cell square), one more than the one
 * white cell the detector needs, as printed tags usually have. */
double poise_layout_backing(double size);

#ifdef __cplusplus
}
#endif
#endif
