/* Torso zone of the body shape solver (paper section 5.2 and the appendix's
 * shape-class weights): the spine (abdomen, chest, neck, head) from a sagittal
 * class + amplitude, a coronal class + amplitude and a transverse amplitude, the
 * abdomen X offset, and the collars from Y/Z amplitudes with aligned/opposed
 * states.
 *
 *   spine X (sagittal, + flexes forward):  dof = sagittal_amp * W_sag[class][joint]
 *                                            (+ abdomen_x_offset on the abdomen)
 *   spine Z (coronal, + tilts toward -X, the character's right):
 *                                          dof = coronal_amp * W_cor[class][joint]
 *   spine Y (transverse, + turns the front toward +X, the left):
 *                                          dof = transverse_amp / 4 on each joint
 *
 * Collars (radians). Y amplitude: aligned + moves both shoulders forward
 * (protraction; closes the chest), opposed + turns the shoulder line like a
 * positive spine twist (left shoulder back, right forward). Z amplitude: aligned +
 * raises both shoulders (a shrug), opposed + raises the left and lowers the right
 * (the shoulder line tilts like a positive coronal bend of the upper spine).
 *
 * The weight table below is the appendix's, as read in DESIGN.md (the scan is
 * damaged): it is the one place to correct it. */
#ifndef POISE_TORSO_H
#define POISE_TORSO_H

#include "poise/body.h"
#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Spine shape classes (paper Figure 4). Large S/C include the lower body in the
 * letter's shape, small ones lie within the spine; straight deforms nothing. */
typedef enum poise_spine_class {
    POISE_SPINE_STRAIGHT = 0,
    POISE_SPINE_LARGE_S,
    POISE_SPINE_LARGE_C,
    POISE_SPINE_SMALL_S,
    POISE_SPINE_SMALL_C,
    POISE_SPINE_CLASS_COUNT
} poise_spine_class;

/* Collar coupling: both shoulders move the same way, or opposite ways. */
typedef enum poise_collar_state {
    POISE_COLLAR_ALIGNED = 0,
    POISE_COLLAR_OPPOSED
} poise_collar_state;

/* Planes of the class weight table. */
typedef enum poise_spine_plane { POISE_PLANE_SAGITTAL = 0, POISE_PLANE_CORONAL } poise_spine_plane;

/* The spine joints the classes act on, in table column order. */
#define POISE_SPINE_JOINTS 4 /* abdomen, chest, neck, head */

/* Weight of a class for a spine joint (0 = abdomen ... 3 = head) in a plane. */
double poise_spine_weight(poise_spine_plane plane, poise_spine_class cls, int spine_joint);

/* "straight", "large-s", "large-c", "small-s", "small-c". */
const char *poise_spine_class_name(poise_spine_class cls);
/* Parses a class name (also accepts "large_s", "LargeS", "Large S"); -1 if unknown. */
int poise_spine_class_from_name(const char *name);
const char *poise_collar_state_name(poise_collar_state s); /* "aligned", "opposed" */
int poise_collar_state_from_name(const char *name);        /* -1 if unknown */

/* Every torso input. */
typedef struct poise_torso {
    poise_spine_class sagittal_class, coronal_class;
    double sagittal, coronal, transverse; /* amplitudes, radians */
    double abdomen_x;                     /* abdomen X offset, radians */
    poise_collar_state collar_y_state, collar_z_state;
    double collar_y, collar_z; /* amplitudes, radians */
} poise_torso;

/* Writes the spine (abdomen, chest, neck, head: X, Y, Z) and collar (Y, Z) DOFs
 * of pose; touches nothing else. */
void poise_torso_apply(const poise_torso *t, poise_pose *pose);

/* Checks classes and states are in range and amplitudes finite: 0, or -1 with a
 * message naming the bad field. */
int poise_torso_check(const poise_torso *t, poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
