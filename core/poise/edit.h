/* Edit files: what a restyle should do to a clip, as JSON (docs/edit-files.md
 * has the schema and examples under docs/examples/edits/).
 *
 *   {"unit": "frames" | "seconds",          times below (default frames)
 *    "layers": [{"set": "posture" | "path/to/set.json",
 *                "params": {"sagittal": 0.3, ..., "sagittal_class": "large-c"},
 *                "intensity": 0.8 | [{"at": 0, "value": 0, "ease": "ease-in-out"}, ...],
 *                "object": [x, y, z] | "joint_name"}],
 *    "reach":   [{"hand": "left" | "right", "target": [x, y, z] | "joint_name",
 *                "offset": [dx, dy, dz], "frames": [first, last],
 *                "blend_in": 10, "blend_out": 10, "swivel": 0}],
 *    "gaze":    [{"target": ..., "frames": [first, last], "blend_in": 10,
 *                "blend_out": 10, "weight": 1}],
 *    "balance": [{"shift": [x, z], "intensity": ...}],   metres, character frame
 *    "exaggerate": {"k": 1.5, "about": "neutral" | "mean"}}
 * A layer has exactly one of "set" or "params". Joint names are canonical
 * (poise_joint_name / poise_end_site_name) or, through the resolver callback, a
 * joint of the source clip. Every error is "<file>:<line>:<column>: <what>":
 * JSON syntax, unknown keys, wrong types, unknown sets, intensities outside a
 * set's range, keys out of order, unknown joints, bad ranges. */
#ifndef POISE_EDIT_H
#define POISE_EDIT_H

#include <stddef.h>

#include "poise/error.h"
#include "poise/restyle.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Resolves a joint name that is not canonical: fills *track (nframes world
 * points, owned by the resolver's user data) and returns 0, or -1 if unknown. */
typedef int (*poise_edit_joint_fn)(void *user, const char *name, const poise_vec3 **track);

typedef struct poise_edit_context {
    double frame_time;         /* seconds per frame (for "unit": "seconds"); > 0 */
    poise_edit_joint_fn joint; /* may be NULL: canonical names only */
    void *user;
    const char *set_dir; /* directory for relative set paths (NULL: as given) */
} poise_edit_context;

/* Parses an edit file into *edit (poise_edit_init first is not needed). */
int poise_edit_load(const char *path, const poise_edit_context *ctx, poise_edit *edit,
                    poise_error *err);
int poise_edit_parse(const char *text, size_t len, const char *name, const poise_edit_context *ctx,
                     poise_edit *edit, poise_error *err);

/* Resolves a joint name (canonical joint, end site, or through ctx->joint) into a
 * point; -1 with "unknown joint 'x'" listing where it looked. */
int poise_edit_point_from_name(const char *name, const poise_edit_context *ctx, poise_point *pt,
                               poise_error *err);

/* Loads a shape set by name: a built-in name, else a JSON file path. */
int poise_edit_load_set(const char *name_or_path, const char *dir, poise_shape_set *set,
                        poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
