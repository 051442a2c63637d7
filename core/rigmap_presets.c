/* Rig-map presets: the skeleton families found in ../shared/data (and the wider
 * world that uses the same names). Each preset is data: a signature (names that
 * must all exist, to tell look-alike families apart) and per canonical target a
 * list of candidate source names. docs/rig-maps.md shows the same tables.
 *
 * Names are written for the left side with placeholders that expand per side:
 *   '@' -> "Left" / "Right",  '#' -> "L" / "R",  '%' -> "l" / "r".
 * Comparison is case-insensitive on the name after its namespace ("mixamorig:").
 * A candidate is accepted only where the hierarchy agrees (it lies below the
 * source of its nearest mapped canonical ancestor and is not used yet), so a name
 * that means different things in different families is decided by structure.
 * End-site entries name the joint whose chain tip is wanted (rigmap_tip).
 * Order matters: the first matching preset wins, so families whose names are a
 * superset of another's come first (cmu-3dsmax before biovision). */
#include <stdio.h>
#include <string.h>

#include "poise/rigmap.h"
#include "rigmap_internal.h"

#define END(e) POISE_RIGMAP_END(e)
#define MAX_ENTRIES 20

typedef struct preset_entry {
    int target;        /* left-side targets are expanded to both sides */
    const char *names; /* '|'-separated candidates, first match wins */
    int required;      /* 1: the preset does not match without it */
} preset_entry;

typedef struct preset {
    const char *name;
    const char *description;
    const char *signature; /* '|'-separated names that must all exist (may be "") */
    preset_entry entries[MAX_ENTRIES];
} preset;

static const preset presets[] = {
    {"bandai",
     "Bandai Namco Research Motion dataset (joint_Root, Hips, Spine, Chest, UpperArm_L, ...)",
     "joint_Root|Toes_L|Toes_R",
     {{POISE_PELVIS, "Hips", 1},
      {POISE_ABDOMEN, "Spine", 1},
      {POISE_CHEST, "Chest", 1},
      {POISE_NECK, "Neck", 1},
      {POISE_HEAD, "Head", 1},
      {POISE_COLLAR_L, "Shoulder_#", 1},
      {POISE_SHOULDER_L, "UpperArm_#", 1},
      {POISE_ELBOW_L, "LowerArm_#", 1},
      {POISE_WRIST_L, "Hand_#", 1},
      {POISE_HIP_L, "UpperLeg_#", 1},
      {POISE_KNEE_L, "LowerLeg_#", 1},
      {POISE_ANKLE_L, "Foot_#", 1},
      {END(POISE_END_HEAD), "Head", 0},
      {END(POISE_END_HAND_L), "Hand_#", 0},
      {END(POISE_END_TOE_L), "Toes_#", 0},
      {-1, NULL, 0}}},
    {"cmu-motionbuilder",
     "CMU mocap, cgspeed MotionBuilder-friendly (LHipJoint, LeftUpLeg, LowerBack, Spine1, "
     "LeftShoulder = clavicle, LeftArm)",
     "LHipJoint|RHipJoint|LowerBack|Neck1",
     {{POISE_PELVIS, "Hips", 1},
      {POISE_ABDOMEN, "Spine", 1},
      {POISE_CHEST, "Spine1", 1},
      {POISE_NECK, "Neck", 1},
      {POISE_HEAD, "Head", 1},
      {POISE_COLLAR_L, "@Shoulder", 1},
      {POISE_SHOULDER_L, "@Arm", 1},
      {POISE_ELBOW_L, "@ForeArm", 1},
      {POISE_WRIST_L, "@Hand", 1},
      {POISE_HIP_L, "@UpLeg", 1},
      {POISE_KNEE_L, "@Leg", 1},
      {POISE_ANKLE_L, "@Foot", 1},
      {END(POISE_END_HEAD), "Head", 0},
      {END(POISE_END_HAND_L), "#Fingers|@FingerBase|@Hand", 0},
      {END(POISE_END_TOE_L), "@ToeBase|@Foot", 0},
      {-1, NULL, 0}}},
    {"cmu-3dsmax",
     "CMU mocap, cgspeed 3dsMax-friendly (LHipJoint, LeftHip, lowerback, Chest2, lowerneck, "
     "LeftCollar, LeftShoulder = upper arm)",
     "LHipJoint|RHipJoint|lowerback|lowerneck",
     {{POISE_PELVIS, "Hips", 1},
      {POISE_ABDOMEN, "Chest", 1},
      {POISE_CHEST, "Chest2", 1},
      {POISE_NECK, "lowerneck", 1},
      {POISE_HEAD, "Head", 1},
      {POISE_COLLAR_L, "@Collar", 1},
      {POISE_SHOULDER_L, "@Shoulder", 1},
      {POISE_ELBOW_L, "@Elbow", 1},
      {POISE_WRIST_L, "@Wrist", 1},
      {POISE_HIP_L, "@Hip", 1},
      {POISE_KNEE_L, "@Knee", 1},
      {POISE_ANKLE_L, "@Ankle", 1},
      {END(POISE_END_HEAD), "Head", 0},
      {END(POISE_END_HAND_L), "#Fingers|%hand|@Wrist", 0},
      {END(POISE_END_TOE_L), "@Toe|@Ankle", 0},
      {-1, NULL, 0}}},
    {"mixamo",
     "Mixamo (mixamorig:Hips, Spine, Spine1, Spine2, LeftShoulder = clavicle, LeftArm, "
     "LeftUpLeg, ...)",
     "Spine1|Spine2",
     {{POISE_PELVIS, "Hips", 1},
      {POISE_ABDOMEN, "Spine", 1},
      {POISE_CHEST, "Spine2", 1},
      {POISE_NECK, "Neck", 1},
      {POISE_HEAD, "Head", 1},
      {POISE_COLLAR_L, "@Shoulder", 1},
      {POISE_SHOULDER_L, "@Arm", 1},
      {POISE_ELBOW_L, "@ForeArm", 1},
      {POISE_WRIST_L, "@Hand", 1},
      {POISE_HIP_L, "@UpLeg", 1},
      {POISE_KNEE_L, "@Leg", 1},
      {POISE_ANKLE_L, "@Foot", 1},
      {END(POISE_END_HEAD), "HeadTop_End|Head", 0},
      {END(POISE_END_HAND_L), "@HandMiddle4|@HandMiddle3|@Hand", 0},
      {END(POISE_END_TOE_L), "@Toe_End|@ToeBase|@Foot", 0},
      {-1, NULL, 0}}},
    {"biovision",
     "Biovision-style (Hips, Chest, Neck, Head, LeftCollar, LeftUpArm or LeftShoulder = upper "
     "arm, LeftLowArm, LeftUpLeg, LeftLowLeg, ...)",
     "LeftCollar|RightCollar",
     {{POISE_PELVIS, "Hips", 1},
      {POISE_ABDOMEN, "Abdomen|Spine", 0},
      {POISE_CHEST, "Chest", 1},
      {POISE_NECK, "Neck", 1},
      {POISE_HEAD, "Head", 1},
      {POISE_COLLAR_L, "@Collar", 1},
      {POISE_SHOULDER_L, "@UpArm|@Shoulder", 1},
      {POISE_ELBOW_L, "@LowArm|@Elbow", 1},
      {POISE_WRIST_L, "@Hand|@Wrist", 1},
      {POISE_HIP_L, "@UpLeg|@Hip", 1},
      {POISE_KNEE_L, "@LowLeg|@Knee", 1},
      {POISE_ANKLE_L, "@Foot|@Ankle", 1},
      {END(POISE_END_HEAD), "Head", 0},
      {END(POISE_END_HAND_L), "@Hand|@Wrist", 0},
      {END(POISE_END_TOE_L), "@Toe|@Foot|@Ankle", 0},
      {-1, NULL, 0}}},
};

#define PRESET_COUNT ((int)(sizeof(presets) / sizeof(presets[0])))

int poise_rigmap_preset_count(void) {
    return PRESET_COUNT;
}

const char *poise_rigmap_preset_name(int i) {
    return i >= 0 && i < PRESET_COUNT ? presets[i].name : NULL;
}

const char *poise_rigmap_preset_description(int i) {
    return i >= 0 && i < PRESET_COUNT ? presets[i].description : NULL;
}

/* Expands side placeholders of one candidate [begin, end) into out. */
static void expand_name(const char *begin, const char *end, int right, char *out, size_t cap) {
    size_t n = 0;
    for (const char *p = begin; p < end; p++) {
        const char *add;
        char one[2] = {*p, 0};
        switch (*p) {
        case '@':
            add = right ? "Right" : "Left";
            break;
        case '#':
            add = right ? "R" : "L";
            break;
        case '%':
            add = right ? "r" : "l";
            break;
        default:
            add = one;
            break;
        }
        for (; *add && n + 1 < cap; add++)
            out[n++] = *add;
    }
    out[n] = 0;
}

/* First joint (not End Site) named `name` that is acceptable for target t. */
static int find_for_target(const poise_clip *clip, const poise_rigmap *map, int t, const char *name,
                           int *found_elsewhere) {
    int a = rigmap_mapped_ancestor(map, t);
    for (int j = 0; j < clip->njoints; j++) {
        if (clip->joints[j].is_end_site || !rigmap_name_eq(clip->joints[j].name, name)) continue;
        *found_elsewhere = j;
        int s = t < POISE_JOINT_COUNT ? j : rigmap_tip(clip, j);
        if (a >= 0 && !rigmap_is_below(clip, s, map->source[a])) continue;
        int used = 0;
        for (int u = 0; u < POISE_JOINT_COUNT; u++)
            used |= map->source[u] == s;
        if (used) continue;
        return s;
    }
    return -1;
}

/* Resolves one (already side-expanded) target. Returns 0, or -1 with err set when a
 * required target has no acceptable candidate. */
static int resolve_entry(const poise_clip *clip, const preset *p, const preset_entry *e, int t,
                         int right, poise_rigmap *map, poise_error *err) {
    char name[128], first[128] = "";
    int misplaced = -1;
    for (const char *c = e->names; *c;) {
        const char *bar = strchr(c, '|');
        const char *stop = bar ? bar : c + strlen(c);
        expand_name(c, stop, right, name, sizeof name);
        if (!first[0]) snprintf(first, sizeof first, "%s", name);
        int s = find_for_target(clip, map, t, name, &misplaced);
        if (s >= 0) {
            map->source[t] = s;
            return 0;
        }
        c = bar ? bar + 1 : stop;
    }
    if (!e->required) return 0;
    if (misplaced >= 0) {
        int a = rigmap_mapped_ancestor(map, t);
        return poise_error_set(err, "preset %s: '%s' is not where %s belongs (below %s '%s')",
                               p->name, clip->joints[misplaced].name, poise_rigmap_target_name(t),
                               a >= 0 ? poise_rigmap_target_name(a) : "the root",
                               a >= 0 ? clip->joints[map->source[a]].name : "");
    }
    return poise_error_set(err, "preset %s: no joint '%s' for %s", p->name, first,
                           poise_rigmap_target_name(t));
}

static int has_joint(const poise_clip *clip, const char *name) {
    for (int j = 0; j < clip->njoints; j++)
        if (!clip->joints[j].is_end_site && rigmap_name_eq(clip->joints[j].name, name)) return 1;
    return 0;
}

static int apply_preset(const poise_clip *clip, const preset *p, poise_rigmap *map,
                        poise_error *err) {
    poise_rigmap_clear(map);
    for (const char *c = p->signature; *c;) {
        const char *bar = strchr(c, '|');
        const char *stop = bar ? bar : c + strlen(c);
        char name[128];
        expand_name(c, stop, 0, name, sizeof name);
        if (!has_joint(clip, name))
            return poise_error_set(err, "preset %s: no joint '%s'", p->name, name);
        c = bar ? bar + 1 : stop;
    }
    /* Targets in canonical order (parents before children), so the nearest mapped
     * ancestor of each is settled before it is resolved. */
    for (int t = 0; t < POISE_RIGMAP_TARGET_COUNT; t++) {
        for (const preset_entry *e = p->entries; e->target >= 0; e++) {
            int right = e->target != t;
            if (e->target != t && !(rigmap_is_left(e->target) && rigmap_mirror(e->target) == t))
                continue;
            if (resolve_entry(clip, p, e, t, right, map, err)) return -1;
        }
    }
    /* End sites that landed on their canonical parent's joint carry no information. */
    for (int e = 0; e < POISE_END_COUNT; e++) {
        int t = POISE_RIGMAP_END(e), parent = poise_end_site_parent(e);
        if (map->source[t] >= 0 && map->source[t] == map->source[parent])
            map->source[t] = POISE_RIGMAP_NONE;
    }
    if (poise_rigmap_check(clip, map, err)) return poise_error_prefix(err, "preset %s", p->name);
    map->method = p->name;
    map->is_preset = 1;
    return 0;
}

int poise_rigmap_from_preset(const poise_clip *clip, const char *name, poise_rigmap *map,
                             poise_error *err) {
    for (int i = 0; i < PRESET_COUNT; i++) {
        if (strcmp(presets[i].name, name)) continue;
        if (apply_preset(clip, &presets[i], map, err)) {
            poise_rigmap_clear(map);
            return -1;
        }
        return 0;
    }
    poise_rigmap_clear(map);
    char known[256] = "";
    for (int i = 0; i < PRESET_COUNT; i++) {
        strncat(known, i ? ", " : "", sizeof known - strlen(known) - 1);
        strncat(known, presets[i].name, sizeof known - strlen(known) - 1);
    }
    return poise_error_set(err, "unknown rig-map preset '%s' (known: %s)", name, known);
}
