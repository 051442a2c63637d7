/* Torso: spine shape classes, transverse twist, abdomen offset, collars (paper
 * section 5.2; weights from the appendix). */
#include "poise/torso.h"

#include <ctype.h>
#include <math.h>
#include <string.h>

/* THE weight table (paper appendix, "Shape Class Weights", best reading of the
 * damaged scan per DESIGN.md). Columns: abdomen, chest, neck, head. */
static const double spine_weights[2][POISE_SPINE_CLASS_COUNT][POISE_SPINE_JOINTS] = {
    /* sagittal: AbX, ChestX, NeckX, HeadX */
    {
        {0, 0, 0, 0},            /* straight */
        {.15, -.10, -.12, -.10}, /* large S */
        {.15, .15, .15, .10},    /* large C */
        {.15, -.20, .06, -.10},  /* small S */
        {-.15, .30, .15, .10},   /* small C */
    },
    /* coronal: AbZ, ChestZ, NeckZ, HeadZ */
    {
        {0, 0, 0, 0},            /* straight */
        {.08, -.10, -.12, -.06}, /* large S */
        {.15, .15, .12, .06},    /* large C */
        {.15, -.20, .12, .06},   /* small S */
        {-.15, .30, .12, .06},   /* small C */
    },
};

static const char *const class_names[POISE_SPINE_CLASS_COUNT] = {"straight", "large-s", "large-c",
                                                                 "small-s", "small-c"};

double poise_spine_weight(poise_spine_plane plane, poise_spine_class cls, int j) {
    if ((int)plane < 0 || plane > POISE_PLANE_CORONAL || (int)cls < 0 ||
        cls >= POISE_SPINE_CLASS_COUNT || j < 0 || j >= POISE_SPINE_JOINTS)
        return 0;
    return spine_weights[plane][cls][j];
}

const char *poise_spine_class_name(poise_spine_class cls) {
    return (int)cls >= 0 && cls < POISE_SPINE_CLASS_COUNT ? class_names[cls] : "?";
}

/* Lower-case letters only: "Large S", "large_s", "LargeS" all become "larges". */
static void squash(const char *in, char *out, size_t cap) {
    size_t k = 0;
    for (; *in && k + 1 < cap; in++)
        if (isalpha((unsigned char)*in)) out[k++] = (char)tolower((unsigned char)*in);
    out[k] = 0;
}

int poise_spine_class_from_name(const char *name) {
    if (!name) return -1;
    char a[32], b[32];
    squash(name, a, sizeof a);
    for (int c = 0; c < POISE_SPINE_CLASS_COUNT; c++) {
        squash(class_names[c], b, sizeof b);
        if (!strcmp(a, b)) return c;
    }
    return -1;
}

const char *poise_collar_state_name(poise_collar_state s) {
    return s == POISE_COLLAR_ALIGNED ? "aligned" : s == POISE_COLLAR_OPPOSED ? "opposed" : "?";
}

int poise_collar_state_from_name(const char *name) {
    if (!name) return -1;
    if (!strcmp(name, "aligned")) return POISE_COLLAR_ALIGNED;
    if (!strcmp(name, "opposed")) return POISE_COLLAR_OPPOSED;
    return -1;
}

static const int spine_joint[POISE_SPINE_JOINTS] = {POISE_ABDOMEN, POISE_CHEST, POISE_NECK,
                                                    POISE_HEAD};

void poise_torso_apply(const poise_torso *t, poise_pose *pose) {
    double twist = t->transverse / POISE_SPINE_JOINTS; /* spread evenly over the spine */
    for (int j = 0; j < POISE_SPINE_JOINTS; j++) {
        int d = poise_joint_first_dof(spine_joint[j]) - 6; /* X, Y, Z */
        pose->angle[d] = t->sagittal * spine_weights[POISE_PLANE_SAGITTAL][t->sagittal_class][j];
        pose->angle[d + 1] = twist;
        pose->angle[d + 2] = t->coronal * spine_weights[POISE_PLANE_CORONAL][t->coronal_class][j];
    }
    pose->angle[POISE_DOF_ABDOMEN_X - 6] += t->abdomen_x;
    /* Collars: DOF signs from the right-hand rule (body.h). A +Y rotation moves the
     * left shoulder (+X side) back and the right shoulder forward; +Z raises the
     * left shoulder and lowers the right. */
    double y = t->collar_y, z = t->collar_z;
    if (t->collar_y_state == POISE_COLLAR_ALIGNED) {
        pose->angle[POISE_DOF_COLLAR_L_Y - 6] = -y;
        pose->angle[POISE_DOF_COLLAR_R_Y - 6] = y;
    } else {
        pose->angle[POISE_DOF_COLLAR_L_Y - 6] = y;
        pose->angle[POISE_DOF_COLLAR_R_Y - 6] = y;
    }
    if (t->collar_z_state == POISE_COLLAR_ALIGNED) {
        pose->angle[POISE_DOF_COLLAR_L_Z - 6] = z;
        pose->angle[POISE_DOF_COLLAR_R_Z - 6] = -z;
    } else {
        pose->angle[POISE_DOF_COLLAR_L_Z - 6] = z;
        pose->angle[POISE_DOF_COLLAR_R_Z - 6] = z;
    }
}

int poise_torso_check(const poise_torso *t, poise_error *err) {
    if ((int)t->sagittal_class < 0 || t->sagittal_class >= POISE_SPINE_CLASS_COUNT)
        return poise_error_set(err,
                               "sagittal class %d unknown (expected straight, large-s, "
                               "large-c, small-s or small-c)",
                               (int)t->sagittal_class);
    if ((int)t->coronal_class < 0 || t->coronal_class >= POISE_SPINE_CLASS_COUNT)
        return poise_error_set(err,
                               "coronal class %d unknown (expected straight, large-s, "
                               "large-c, small-s or small-c)",
                               (int)t->coronal_class);
    if ((t->collar_y_state != POISE_COLLAR_ALIGNED && t->collar_y_state != POISE_COLLAR_OPPOSED) ||
        (t->collar_z_state != POISE_COLLAR_ALIGNED && t->collar_z_state != POISE_COLLAR_OPPOSED))
        return poise_error_set(err, "collar state unknown (expected aligned or opposed)");
    const double v[6] = {t->sagittal,  t->coronal,  t->transverse,
                         t->abdomen_x, t->collar_y, t->collar_z};
    static const char *const names[6] = {"sagittal",  "coronal",  "transverse",
                                         "abdomen_x", "collar_y", "collar_z"};
    for (int i = 0; i < 6; i++)
        if (!isfinite(v[i]))
            return poise_error_set(err, "torso %s amplitude is %g (not finite)", names[i], v[i]);
    return 0;
}
