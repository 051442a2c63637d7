/* Rig maps: which joint of a source clip plays each canonical joint.
 *
 * A rig map assigns every canonical joint (body.h: pelvis ... ankle_r) and every
 * canonical end site (head_top, hand_l, hand_r, toe_l, toe_r) a joint index of one
 * source clip, or POISE_RIGMAP_NONE. Mapping looks only at names and at the
 * hierarchy, never at rest-pose geometry: rest poses differ between rigs (T-pose,
 * A-pose, Bandai's bones-along-X pose), so a map that assumed one would be wrong on
 * the others.
 *
 * Three ways to get a map (docs/rig-maps.md has the tables):
 * - presets for the skeleton families we know (poise_rigmap_preset_name lists
 *   them: "bandai", "cmu-motionbuilder", "cmu-3dsmax", "mixamo", "biovision").
 *   A preset matches a clip when all its required joints are present (names
 *   compared case-insensitively after dropping a namespace such as "mixamorig:")
 *   and they nest as the canonical body does (e.g. the upper arm below the
 *   collar). This is how "LeftShoulder" is the clavicle in CMU MotionBuilder and
 *   Mixamo files (it has an upper-arm child "LeftArm") but the upper arm in
 *   3dsMax/Biovision files (it hangs below "LeftCollar").
 * - a name heuristic for other rigs: names split into tokens (left/right/l/r,
 *   upper/fore/arm/leg/thigh/shin/foot/toe/spine/neck/head/clavicle/shoulder/hip,
 *   ...), then the chains are resolved by structure (pelvis = the common ancestor
 *   of the hips, chest = the common ancestor of the collars, ...).
 * - a JSON map file that overrides single entries (schema in docs/rig-maps.md).
 *
 * Every map is checked: each mapped joint lies below the source joint of its
 * nearest mapped canonical ancestor, and no source joint plays two canonical
 * joints.
 *
 * The map holds indices into one clip: it is valid for that clip (and copies of it
 * with the same hierarchy) only. Plain data, no ownership. */
#ifndef POISE_RIGMAP_H
#define POISE_RIGMAP_H

#include <stddef.h>

#include "poise/body.h"
#include "poise/clip.h"
#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define POISE_RIGMAP_NONE (-1)

/* Targets: canonical joints 0 .. POISE_JOINT_COUNT-1 (poise_joint), then end sites
 * POISE_JOINT_COUNT + poise_end_site. */
#define POISE_RIGMAP_TARGET_COUNT (POISE_JOINT_COUNT + POISE_END_COUNT)
#define POISE_RIGMAP_END(e) (POISE_JOINT_COUNT + (e))

typedef struct poise_rigmap {
    /* source[t]: index into clip->joints of the joint playing target t, or
     * POISE_RIGMAP_NONE. End-site targets point at a source End Site or at a
     * source joint that ends the chain (e.g. Bandai's Toes_L, whose End Site has
     * zero length); they are left unmapped when the only candidate coincides with
     * the canonical parent (a zero-length End Site under the head or a hand). */
    int source[POISE_RIGMAP_TARGET_COUNT];
    /* How the map was made: a preset name, "heuristic", "file" (a map file with
     * "base": "none"), or "none" (empty). Static string, never NULL. */
    const char *method;
    /* 1 when method is a preset name. */
    int is_preset;
    /* Number of entries set by a map file (0 without one). */
    int overrides;
} poise_rigmap;

/* Empties the map: every target POISE_RIGMAP_NONE, method "none". */
void poise_rigmap_clear(poise_rigmap *map);

/* Canonical name of a target: poise_joint_name / poise_end_site_name. */
const char *poise_rigmap_target_name(int target);
/* Target index for a canonical joint or end-site name, or -1. */
int poise_rigmap_target_from_name(const char *name);

/* ---- presets ---- */
int poise_rigmap_preset_count(void);
/* Name (e.g. "cmu-motionbuilder") and one-line description of preset i; NULL when
 * i is out of range. */
const char *poise_rigmap_preset_name(int i);
const char *poise_rigmap_preset_description(int i);
/* Maps clip with the named preset. Returns 0 when the preset matches; otherwise
 * non-zero with err naming the first required joint that is missing or misplaced
 * (and *map cleared). Unknown preset names are an error too. */
int poise_rigmap_from_preset(const poise_clip *clip, const char *preset, poise_rigmap *map,
                             poise_error *err);

/* ---- heuristic ---- */
/* Maps clip from its joint names and hierarchy (see above). Fills what it can;
 * returns the number of canonical joints (not end sites) mapped. method becomes
 * "heuristic". */
int poise_rigmap_heuristic(const poise_clip *clip, poise_rigmap *map);

/* ---- automatic ---- */
/* The first preset (in poise_rigmap_preset_name order) that matches, else the
 * heuristic. Returns the number of canonical joints mapped. */
int poise_rigmap_guess(const poise_clip *clip, poise_rigmap *map);

/* ---- map files ---- */
/* Reads a JSON map file and applies it (schema: docs/rig-maps.md):
 *   {"base": "auto" | "heuristic" | "none" | <preset>,   (optional, default "auto")
 *    "map": {"<canonical joint or end site>": "<source joint name>" | null, ...}}
 * "base" sets the starting map (computed for clip), "map" overrides entries.
 * Errors (non-zero return, *map untouched): JSON syntax ("<path>:<line>:<col>:
 * <what>"), unknown keys or canonical names, source names not in the clip, a base
 * preset that does not match, and a resulting map that fails
 * poise_rigmap_check. */
int poise_rigmap_load(const char *path, const poise_clip *clip, poise_rigmap *map,
                      poise_error *err);
/* Same from memory; name is used in messages in place of a path. */
int poise_rigmap_parse(const char *text, size_t len, const char *name, const poise_clip *clip,
                       poise_rigmap *map, poise_error *err);

/* ---- queries ---- */
/* Checks a map against clip: indices in range, each mapped target below the source
 * of its nearest mapped canonical ancestor, no source joint used for two canonical
 * joints. 0 when consistent; otherwise err names the offending target. */
int poise_rigmap_check(const poise_clip *clip, const poise_rigmap *map, poise_error *err);

/* Canonical joints (not end sites) left unmapped, in poise_joint order: writes
 * their indices to out (room for POISE_JOINT_COUNT) and returns how many. */
int poise_rigmap_unmapped_joints(const poise_rigmap *map, int *out);
/* Same for end sites (out: room for POISE_END_COUNT poise_end_site values). */
int poise_rigmap_unmapped_end_sites(const poise_rigmap *map, int *out);

/* ---- standing height ---- */
typedef struct poise_rigmap_height {
    double height_m;     /* the estimate, metres; NAN when the map lacks what it needs */
    double measured_m;   /* top-to-floor vertical extent (see below), metres, or NAN */
    double legs_m;       /* estimate from leg bone lengths (see below), metres, or NAN */
    int top_is_head_top; /* 1: the measurement reached a head_top end site; 0: it
                            stopped at the head joint (height_m then adds the crown) */
    int frame;           /* frame whose pose gave measured_m (-1: the rest pose) */
    /* Which rule gave height_m: "head_top" (measured to a head_top end site),
     * "head+crown" (measured to the head joint, crown added), "legs", or "none". */
    const char *source;
} poise_rigmap_height;

/* Standing height of the clip's performer in metres, robust to rest poses that are
 * not standing (Bandai's zero pose lies along X) and to clips that do not start
 * upright (a bow, a crouch):
 * - measured_m = max over up to 256 evenly spaced frames, and the rest pose when
 *   it looks like a standing pose (pelvis-to-top within 30 degrees of +Y and each
 *   hip-to-ankle within 30 degrees of -Y: T- and A-poses pass, Bandai's
 *   bones-along-X pose does not; always when the clip has no frames), of
 *   y(top) - min y(feet), with top = the head_top end site (else the head joint)
 *   and feet = ankles and toes, Y up, in metres (clip unit applied). Both points
 *   move together, so travel and jumps do not inflate it; only a pose taller than
 *   standing (tiptoe) can, by a few centimetres.
 * - legs_m = mean over sides of (hip-knee + knee-ankle bone length) / 0.491, the
 *   hip-to-ankle fraction of stature in Winter's anthropometric table; bone
 *   lengths do not depend on the pose at all.
 * - height_m = measured_m when the top is a head_top end site; when it is only
 *   the head joint, measured_m + 0.10 * legs_m (Winter: skull base to crown is
 *   about a tenth of stature, ~0.2 of the 0.491 leg) — or legs_m alone when
 *   nothing upright was measured (no frame where the top is above the feet by
 *   more than 0.6 of legs_m).
 * Returns 0 and fills *out; non-zero (err says what is missing) when neither
 * estimate can be made. */
int poise_rigmap_height_m(const poise_clip *clip, const poise_rigmap *map, poise_rigmap_height *out,
                          poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
