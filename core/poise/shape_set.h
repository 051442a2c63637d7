/* Shape sets (paper section 6): a name, an intensity and optional world points
 * -> the full parameter set of the shape solver (states + a numeric shape vector).
 *
 * A pose is a set of states (spine classes, collar couplings, dominant foot,
 * whether the head looks at the object) and a shape vector of numbers (the
 * POISE_SHAPE_DIM values below). The zero vector is the neutral stance for any
 * states. A shape set defines, procedurally:
 *  - keyed shape vectors at intensities on either side of 0; the value of each
 *    parameter interpolates piecewise-linearly from the origin through its keys
 *    and extrapolates beyond the outermost one along the last segment;
 *  - a curve per parameter (ease-in/out, smooth, an onset before which the
 *    parameter stays 0, a bias) that reshapes the intensity on its way through
 *    the keys, so parts of the body change at their own pace (knees bending only
 *    near the hunched end of the posture scale);
 *  - a direction per parameter: its value is multiplied by a component of the
 *    horizontal direction from the character to the object (recoil leans away
 *    from wherever the spider is);
 *  - state switches at intensity thresholds (the sagittal class of the posture
 *    scale is Large C below 0 and Small S above);
 *  - anticipation: with no keys on the negative side, negative intensities give
 *    the negated, reduced vector -a * v(|i|), a wind-up before the motion.
 * Small seeded perturbations (poise_shape_vector_perturb) vary a pose without
 * leaving its region of shape space.
 *
 * Built-in sets (poise_shape_set_builtin) are defined in the same JSON schema as
 * user sets (docs/shape-sets.md), embedded as strings: both are one mechanism.
 *
 * Object frame: directions are measured in the character frame of the feet (X
 * from the right ankle to the left ankle, horizontal; Z = facing; origin between
 * the ankles), from the origin to the object, horizontally, normalised:
 * (dx, dz) with dx > 0 when the object is on the character's left. An object
 * straight above or below the origin gives (0, 0). */
#ifndef POISE_SHAPE_SET_H
#define POISE_SHAPE_SET_H

#include "poise/error.h"
#include "poise/shape_solver.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The numeric shape vector: offsets added to the base parameters. */
typedef enum poise_shape_param {
    POISE_SP_SAGITTAL = 0, /* spine amplitudes (rad) */
    POISE_SP_CORONAL,
    POISE_SP_TRANSVERSE,
    POISE_SP_COLLAR_Y,
    POISE_SP_COLLAR_Z,
    POISE_SP_ABDOMEN_X,
    POISE_SP_PELVIS_X, /* desired pelvis angles (rad) */
    POISE_SP_PELVIS_Y,
    POISE_SP_PELVIS_Z,
    POISE_SP_KNEE_L, /* knee bends (rad) */
    POISE_SP_KNEE_R,
    POISE_SP_BALANCE_U, /* balance target shift in the feet frame (FEET mode) */
    POISE_SP_BALANCE_V,
    POISE_SP_SHIFT_X, /* balance target shift, metres, character frame (X left, Z forward) */
    POISE_SP_SHIFT_Z,
    POISE_SP_ARM_OUT_L, /* free-arm parameters and swivel (rad) */
    POISE_SP_ARM_OUT_R,
    POISE_SP_ARM_FORWARD_L,
    POISE_SP_ARM_FORWARD_R,
    POISE_SP_ELBOW_L,
    POISE_SP_ELBOW_R,
    POISE_SP_SWIVEL_L,
    POISE_SP_SWIVEL_R,
    POISE_SP_HEAD_WEIGHT, /* head/eye weight when the head looks at the object, [0, 1] */
    POISE_SHAPE_DIM
} poise_shape_param;

/* "sagittal", ..., "head_weight" (the JSON keys). */
const char *poise_shape_param_name(int param);
int poise_shape_param_from_name(const char *name); /* -1 if unknown */

/* States a set may fix. -1 = not set (keep the base parameters' state). */
typedef enum poise_shape_state_id {
    POISE_ST_SAGITTAL_CLASS = 0, /* poise_spine_class */
    POISE_ST_CORONAL_CLASS,      /* poise_spine_class */
    POISE_ST_COLLAR_Y,           /* poise_collar_state */
    POISE_ST_COLLAR_Z,           /* poise_collar_state */
    POISE_ST_DOMINANT,           /* POISE_LEFT / POISE_RIGHT */
    POISE_ST_GAZE_OBJECT,        /* 1: look at the object with head_weight */
    POISE_SHAPE_STATE_COUNT
} poise_shape_state_id;

/* "sagittal_class", "coronal_class", "collar_y_state", "collar_z_state",
 * "dominant", "gaze_object". */
const char *poise_shape_state_name(int state);
/* Name of a state's value ("large-c", "opposed", "left", "true"). */
const char *poise_shape_state_value_name(int state, int value);

/* Per-parameter intensity curves. The intensity's magnitude is normalised by
 * the outermost key of its side (u = |i| / |t_last|), reshaped, and scaled back
 * before interpolating through the keys. Beyond u = 1 every curve continues
 * linearly with its slope at 1, so extrapolation stays smooth. */
typedef enum poise_curve_kind {
    POISE_CURVE_LINEAR = 0, /* u */
    POISE_CURVE_EASE_IN,    /* u^2: slow start */
    POISE_CURVE_EASE_OUT,   /* 1 - (1 - u)^2: fast start, flat at the key */
    POISE_CURVE_SMOOTH      /* 3u^2 - 2u^3: flat at both ends */
} poise_curve_kind;

typedef struct poise_shape_curve {
    poise_curve_kind kind;
    double onset; /* [0, 1): the parameter stays 0 until u > onset, then the curve
                     runs over (onset, 1] */
    double bias;  /* (0, 1): Perlin bias u^(log bias / log 0.5); 0.5 (or 0) = none;
                     > 0.5 emphasises the low-intensity end */
} poise_shape_curve;

/* Object-direction factors a parameter's value is multiplied by. */
typedef enum poise_shape_dir {
    POISE_DIR_NONE = 0,
    POISE_DIR_X,       /* dx: + when the object is on the character's left */
    POISE_DIR_Z,       /* dz: + when the object is in front */
    POISE_DIR_NEG_X,   /* -dx */
    POISE_DIR_NEG_Z,   /* -dz */
    POISE_DIR_ABS_X,   /* |dx| */
    POISE_DIR_ABS_Z,   /* |dz| */
    POISE_DIR_BEARING, /* atan2(dx, dz): the object's bearing, rad (0 ahead, +pi/2 left) */
    POISE_DIR_NEG_BEARING,
    POISE_DIR_COUNT
} poise_shape_dir;

/* "none", "x", "z", "-x", "-z", "abs-x", "abs-z", "bearing", "-bearing". */
const char *poise_shape_dir_name(int dir);

#define POISE_SHAPE_MAX_KEYS 8
#define POISE_SHAPE_MAX_SWITCHES 8
#define POISE_SHAPE_MAX_FIGURE 8

typedef struct poise_shape_key {
    double at;                     /* intensity of the key, != 0 */
    double value[POISE_SHAPE_DIM]; /* keyed values (where has[] is set) */
    unsigned char has[POISE_SHAPE_DIM];
} poise_shape_key;

/* state := below when intensity < at, else above. */
typedef struct poise_shape_switch {
    int state; /* poise_shape_state_id */
    double at;
    int below, above;
} poise_shape_switch;

/* A shape set. Plain data (fixed arrays), copy freely. */
typedef struct poise_shape_set {
    char name[64];
    char description[256];
    double min_intensity, max_intensity; /* accepted range */
    int states[POISE_SHAPE_STATE_COUNT]; /* constant states, -1 = not set */
    int nkeys;
    poise_shape_key keys[POISE_SHAPE_MAX_KEYS];
    poise_shape_curve curve[POISE_SHAPE_DIM];
    poise_shape_dir dir[POISE_SHAPE_DIM];
    int nswitches;
    poise_shape_switch switches[POISE_SHAPE_MAX_SWITCHES];
    double anticipation;       /* >= 0: negative side = -anticipation * v(|i|) when no
                                  negative keys exist; 0 = negative side is zero */
    int has_object;            /* the set reacts to an object */
    poise_vec3 default_object; /* used when none is given: character frame of the
                                  feet (X left, Y up from the floor, Z forward), m */
    int nfigure;               /* intensities the paper's figures show (informative) */
    double figure[POISE_SHAPE_MAX_FIGURE];
} poise_shape_set;

/* The result of evaluating a set: states + shape vector (+ the object, for the
 * gaze). */
typedef struct poise_shape_vector {
    double v[POISE_SHAPE_DIM];
    int states[POISE_SHAPE_STATE_COUNT]; /* -1 = keep base */
    int has_object;
    poise_vec3 object; /* world */
} poise_shape_vector;

/* ---- built-ins and files ---- */

/* Number of built-in sets and their names, in listing order: posture,
 * beauty-line, recoil, strong-recoil, interest, interest-c. */
int poise_shape_set_builtin_count(void);
const char *poise_shape_set_builtin_name(int i);
/* The JSON text of a built-in (the same schema as user files). */
const char *poise_shape_set_builtin_json(int i);
/* Loads a built-in by name; -1 with "unknown shape set 'x' (known: ...)" else. */
int poise_shape_set_builtin(const char *name, poise_shape_set *set, poise_error *err);

/* Parses a shape set (docs/shape-sets.md). Syntax errors and semantic errors both
 * give "<name>:<line>:<column>: ..." (semantic errors point at the offending key). */
int poise_shape_set_parse(const char *text, const char *name, poise_shape_set *set,
                          poise_error *err);
int poise_shape_set_load(const char *path, poise_shape_set *set, poise_error *err);
/* A set as JSON text in the schema (malloc'd, caller frees); NULL on failure. */
char *poise_shape_set_to_json(const poise_shape_set *set);

/* ---- evaluation ---- */

/* Evaluates a set at an intensity. object: world point or NULL (the set's default
 * object, carried onto the feet). feet: the stance (world ankle frames). Errors:
 * intensity outside the set's range or not finite, object not finite, a value
 * that overflows (a key too steep for the range: never a NaN or inf vector). */
int poise_shape_set_eval(const poise_shape_set *set, double intensity, const poise_vec3 *object,
                         const poise_xform feet[2], poise_shape_vector *out, poise_error *err);

/* The intensities at which the set's states switch (sorted, deduplicated);
 * returns the count (<= POISE_SHAPE_MAX_SWITCHES). */
int poise_shape_set_switch_points(const poise_shape_set *set, double *at);

/* 1 if the set drives parameter p (some key gives it a non-zero value). */
int poise_shape_set_drives(const poise_shape_set *set, int p);

/* out = base + vector: adds the shape vector to the base parameters and sets the
 * states the vector fixes. Balance shifts: balance_u/v add to the FEET target,
 * shift_x/z (character frame) to its world offset. With gaze_object set and an
 * object, the head looks at the object with weight clamp(head_weight, 0, 1)
 * (an explicit gaze in base wins). */
void poise_shape_vector_apply(const poise_shape_vector *vec, const poise_shape_params *base,
                              poise_shape_params *out);

/* Anticipation: out = -reduce * v (states kept). reduce in [0, 1] typically. */
void poise_shape_vector_anticipate(const poise_shape_vector *v, double reduce,
                                   poise_shape_vector *out);

/* Small seeded perturbation: each value moves by scale * (|v| + floor) * n with n
 * uniform in [-1, 1] from a deterministic generator seeded by seed (same seed,
 * same result); floor is 0.05 rad for angles and amplitudes, 0.02 for balance
 * u/v, 0.005 m for shifts, 0 for the head weight. When only_driven is a set
 * (not NULL), parameters that set does not drive are left unchanged. */
void poise_shape_vector_perturb(const poise_shape_vector *v, unsigned long long seed, double scale,
                                const poise_shape_set *only_driven, poise_shape_vector *out);

#ifdef __cplusplus
}
#endif
#endif
