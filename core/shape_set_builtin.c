/* The built-in shape sets of the paper (section 7, Figures 1, 6, 7, 8), written
 * in the same JSON schema as user sets (docs/shape-sets.md) and parsed by the
 * same code: one mechanism. Values are radians (amplitudes multiply the class
 * weights of poise/torso.h), metres for shifts. Directions: "x" multiplies by the
 * object's leftward component, "z" by its forward one (poise/shape_set.h). */
#include <stdio.h>
#include <string.h>

#include "poise/shape_set.h"

/* Alberts' posture scale (Figure 6): -1 hunched ... 0 relaxed ... +1 over-erect.
 * The sagittal class is Small S on the erect side and Large C on the hunched side,
 * switching as the amplitude passes through zero; the knees stay straight until
 * 60% of the way to the hunched end. */
static const char posture[] =
    "{\n"
    "  \"name\": \"posture\",\n"
    "  \"description\": \"Alberts' posture scale: -1 hunched, 0 relaxed, +1 over-erect "
    "(Small S spine above 0, Large C below; knees bend only near the hunched end)\",\n"
    "  \"intensity\": [-1.5, 1.5],\n"
    "  \"states\": {\"coronal_class\": \"straight\", \"collar_y_state\": \"aligned\", "
    "\"collar_z_state\": \"aligned\"},\n"
    "  \"switches\": [{\"state\": \"sagittal_class\", \"at\": 0, \"below\": \"large-c\", "
    "\"above\": \"small-s\"}],\n"
    "  \"keys\": [\n"
    "    {\"at\": 1, \"values\": {\"sagittal\": 1.2, \"abdomen_x\": -0.06, \"collar_y\": -0.12, "
    "\"collar_z\": 0.04, \"pelvis_x\": 0.04}},\n"
    "    {\"at\": -1, \"values\": {\"sagittal\": 1.5, \"collar_y\": 0.15, \"collar_z\": -0.08, "
    "\"pelvis_x\": -0.1, \"knee_l\": 0.3, \"knee_r\": 0.3, \"arm_forward_l\": 0.1, "
    "\"arm_forward_r\": 0.1, \"elbow_l\": 0.2, \"elbow_r\": 0.2}}\n"
    "  ],\n"
    "  \"curves\": {\"knee_l\": {\"kind\": \"linear\", \"onset\": 0.6}, "
    "\"knee_r\": {\"kind\": \"linear\", \"onset\": 0.6}}\n"
    "}\n";

/* The beauty line (Figure 1, second pose): a coronal S through legs and torso,
 * weight on the straight (dominant) leg, the other knee bent and its hip dropped;
 * the bent knee and the dominant foot change side with the sign. */
static const char beauty_line[] =
    "{\n"
    "  \"name\": \"beauty-line\",\n"
    "  \"description\": \"The S curve (beauty line): coronal Large S, weight on the straight "
    "leg; + bends the left knee, - the right\",\n"
    "  \"intensity\": [-1.5, 1.5],\n"
    "  \"states\": {\"coronal_class\": \"large-s\", \"sagittal_class\": \"straight\", "
    "\"collar_z_state\": \"opposed\"},\n"
    "  \"switches\": [{\"state\": \"dominant\", \"at\": 0, \"below\": \"left\", \"above\": "
    "\"right\"}],\n"
    "  \"keys\": [\n"
    "    {\"at\": 1, \"values\": {\"coronal\": 1.4, \"knee_l\": 0.35, \"pelvis_z\": -0.08, "
    "\"balance_u\": -0.3, \"collar_z\": 0.06, \"arm_out_l\": 0.1}},\n"
    "    {\"at\": -1, \"values\": {\"coronal\": -1.4, \"knee_r\": 0.35, \"pelvis_z\": 0.08, "
    "\"balance_u\": -0.3, \"collar_z\": -0.06, \"arm_out_r\": 0.1}}\n"
    "  ]\n"
    "}\n";

/* Recoil (Figure 7, upper left): Large C in both planes leaning away from the
 * object, collars opposed in Y and Z, weight shift and pelvis turn away. The
 * head keeps an eye on the object. Negative intensities wind up toward it. */
static const char recoil[] =
    "{\n"
    "  \"name\": \"recoil\",\n"
    "  \"description\": \"Recoil from the object: Large C coronal and sagittal away from it, "
    "collars opposed, weight shift and pelvis turn away (Fig. 7 upper left)\",\n"
    "  \"intensity\": [-1, 2],\n"
    "  \"states\": {\"sagittal_class\": \"large-c\", \"coronal_class\": \"large-c\", "
    "\"collar_y_state\": \"opposed\", \"collar_z_state\": \"opposed\", \"gaze_object\": true},\n"
    "  \"keys\": [\n"
    "    {\"at\": 1, \"values\": {\"sagittal\": 1.1, \"coronal\": 1.1, \"transverse\": 0.35, "
    "\"collar_y\": 0.1, \"collar_z\": 0.08, \"pelvis_y\": 0.2, \"shift_x\": 0.035, "
    "\"shift_z\": 0.035, \"arm_forward_l\": 0.25, \"arm_forward_r\": 0.25, \"elbow_l\": 0.5, "
    "\"elbow_r\": 0.5, \"head_weight\": 0.6}}\n"
    "  ],\n"
    "  \"directions\": {\"sagittal\": \"-z\", \"coronal\": \"x\", \"transverse\": \"-x\", "
    "\"collar_y\": \"-x\", \"collar_z\": \"x\", \"pelvis_y\": \"-x\", \"shift_x\": \"-x\", "
    "\"shift_z\": \"-z\"},\n"
    "  \"anticipation\": 0.3,\n"
    "  \"object\": [0, 1.2, 1.0]\n"
    "}\n";

/* Strong recoil (Figure 7 upper right, Figure 8): coronal Large S, sagittal Small
 * C (the pelvis pulled back under a curled chest), collars opposed in Y and
 * aligned in Z (shoulders raised), bigger weight shift and pelvis turn. */
static const char strong_recoil[] =
    "{\n"
    "  \"name\": \"strong-recoil\",\n"
    "  \"description\": \"Strong recoil: coronal Large S, sagittal Small C, collars opposed "
    "in Y and raised (aligned Z), larger weight shift and pelvis turn away (Fig. 7 upper right, "
    "Fig. 8)\",\n"
    "  \"intensity\": [-1, 2],\n"
    "  \"states\": {\"sagittal_class\": \"small-c\", \"coronal_class\": \"large-s\", "
    "\"collar_y_state\": \"opposed\", \"collar_z_state\": \"aligned\", \"gaze_object\": true},\n"
    "  \"keys\": [\n"
    "    {\"at\": 1, \"values\": {\"sagittal\": 1.0, \"coronal\": 1.4, \"transverse\": 0.5, "
    "\"collar_y\": 0.14, \"collar_z\": 0.18, \"abdomen_x\": -0.08, \"pelvis_y\": 0.35, "
    "\"shift_x\": 0.055, \"shift_z\": 0.055, \"knee_l\": 0.12, \"knee_r\": 0.12, "
    "\"arm_forward_l\": 0.5, \"arm_forward_r\": 0.5, \"arm_out_l\": 0.15, \"arm_out_r\": 0.15, "
    "\"elbow_l\": 1.0, \"elbow_r\": 1.0, \"head_weight\": 0.85}}\n"
    "  ],\n"
    "  \"directions\": {\"abdomen_x\": \"abs-z\", \"coronal\": \"x\", \"transverse\": \"-x\", "
    "\"collar_y\": \"-x\", \"pelvis_y\": \"-x\", \"shift_x\": \"-x\", \"shift_z\": \"-z\"},\n"
    "  \"anticipation\": 0.3,\n"
    "  \"object\": [0, 1.2, 1.0],\n"
    "  \"figure\": [0.25, 0.5, 0.75, 1.0]\n"
    "}\n";

/* Interest (Figure 7 lower left): Large S in both planes leaning toward the
 * object with the chest open, collars aligned in each dimension. */
static const char interest[] =
    "{\n"
    "  \"name\": \"interest\",\n"
    "  \"description\": \"Interest in the object: Large S coronal and sagittal toward it, "
    "collars aligned (back, slightly raised), weight toward it (Fig. 7 lower left)\",\n"
    "  \"intensity\": [-1, 2],\n"
    "  \"states\": {\"sagittal_class\": \"large-s\", \"coronal_class\": \"large-s\", "
    "\"collar_y_state\": \"aligned\", \"collar_z_state\": \"aligned\", \"gaze_object\": true},\n"
    "  \"keys\": [\n"
    "    {\"at\": 1, \"values\": {\"sagittal\": 1.3, \"coronal\": 1.3, \"abdomen_x\": 0.06, "
    "\"transverse\": 0.35, \"collar_y\": -0.08, \"collar_z\": 0.04, \"pelvis_y\": 0.15, "
    "\"shift_x\": 0.035, \"shift_z\": 0.035, \"arm_out_l\": 0.08, \"arm_out_r\": 0.08, "
    "\"elbow_l\": 0.3, \"elbow_r\": 0.3, \"head_weight\": 1.0}}\n"
    "  ],\n"
    "  \"directions\": {\"sagittal\": \"z\", \"abdomen_x\": \"z\", \"coronal\": \"-x\", "
    "\"transverse\": \"x\", \"pelvis_y\": \"x\", \"shift_x\": \"x\", \"shift_z\": \"z\"},\n"
    "  \"anticipation\": 0.3,\n"
    "  \"object\": [0, 1.2, 1.0]\n"
    "}\n";

/* Interest, C form (Figure 7 lower right): Large C in both planes curling toward
 * the object, collars aligned (forward: closing around it). */
static const char interest_c[] =
    "{\n"
    "  \"name\": \"interest-c\",\n"
    "  \"description\": \"Interest, curled: Large C coronal and sagittal toward the object, "
    "collars aligned forward, weight toward it (Fig. 7 lower right)\",\n"
    "  \"intensity\": [-1, 2],\n"
    "  \"states\": {\"sagittal_class\": \"large-c\", \"coronal_class\": \"large-c\", "
    "\"collar_y_state\": \"aligned\", \"collar_z_state\": \"aligned\", \"gaze_object\": true},\n"
    "  \"keys\": [\n"
    "    {\"at\": 1, \"values\": {\"sagittal\": 1.2, \"coronal\": 1.1, \"transverse\": 0.35, "
    "\"collar_y\": 0.12, \"collar_z\": -0.04, \"pelvis_y\": 0.15, \"shift_x\": 0.04, "
    "\"shift_z\": 0.04, \"knee_l\": 0.08, \"knee_r\": 0.08, \"elbow_l\": 0.35, "
    "\"elbow_r\": 0.35, \"head_weight\": 1.0}}\n"
    "  ],\n"
    "  \"directions\": {\"sagittal\": \"z\", \"coronal\": \"-x\", \"transverse\": \"x\", "
    "\"pelvis_y\": \"x\", \"shift_x\": \"x\", \"shift_z\": \"z\"},\n"
    "  \"anticipation\": 0.3,\n"
    "  \"object\": [0, 1.2, 1.0]\n"
    "}\n";

static const struct {
    const char *name, *json;
} builtins[] = {
    {"posture", posture},   {"beauty-line", beauty_line},
    {"recoil", recoil},     {"strong-recoil", strong_recoil},
    {"interest", interest}, {"interest-c", interest_c},
};
#define NBUILTIN ((int)(sizeof builtins / sizeof builtins[0]))

int poise_shape_set_builtin_count(void) {
    return NBUILTIN;
}

const char *poise_shape_set_builtin_name(int i) {
    return i >= 0 && i < NBUILTIN ? builtins[i].name : NULL;
}

const char *poise_shape_set_builtin_json(int i) {
    return i >= 0 && i < NBUILTIN ? builtins[i].json : NULL;
}

int poise_shape_set_builtin(const char *name, poise_shape_set *set, poise_error *err) {
    for (int i = 0; i < NBUILTIN; i++) {
        if (strcmp(builtins[i].name, name)) continue;
        char where[96];
        snprintf(where, sizeof where, "built-in shape set %s", name);
        return poise_shape_set_parse(builtins[i].json, where, set, err);
    }
    return poise_error_set(err,
                           "unknown shape set '%s' (known: posture, beauty-line, recoil, "
                           "strong-recoil, interest, interest-c; or --shape FILE.json)",
                           name);
}
