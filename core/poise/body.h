/* The canonical body: 48 DOFs (paper section 3), proportions, mass model.
 *
 * Frames and units: metres, radians; world Y up, character faces +Z, +X is the
 * character's left; floor y = 0. In the rest pose (every angle 0) the body stands
 * upright facing +Z with the arms hanging at its sides, feet flat on the floor
 * under the hips, every joint frame aligned with the world.
 *
 * DOFs: root position (3) and orientation (3) plus 42 rotations. 3-DOF joints
 * compose as R = Rz * Rx * Ry (BVH "Zrotation Xrotation Yrotation"); 2-DOF joints
 * keep the same order with one factor missing (collar: Rz * Ry; ankle: Rz * Rx);
 * 1-DOF joints (elbow, knee) rotate about X. Sign conventions that follow from the
 * right-hand rule about +X (left): positive spine/neck/head X flexes forward;
 * positive knee X flexes the knee (shank swings back); negative elbow X flexes the
 * elbow (forearm swings forward); negative hip X lifts the thigh forward; positive
 * ankle X points the toes down.
 *
 * Root orientation is a unit quaternion in poise_pose; in DOF vectors (for names,
 * limits and Jacobians) its three DOFs are rotations about the world X, Y, Z axes
 * applied on the left (small-angle perturbations of the root). */
#ifndef POISE_BODY_H
#define POISE_BODY_H

#include "poise/error.h"
#include "poise/math.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Joints, parents before children (this is also the BVH order we write). */
typedef enum poise_joint {
    POISE_PELVIS = 0,
    POISE_ABDOMEN,
    POISE_CHEST,
    POISE_NECK,
    POISE_HEAD,
    POISE_COLLAR_L,
    POISE_SHOULDER_L,
    POISE_ELBOW_L,
    POISE_WRIST_L,
    POISE_COLLAR_R,
    POISE_SHOULDER_R,
    POISE_ELBOW_R,
    POISE_WRIST_R,
    POISE_HIP_L,
    POISE_KNEE_L,
    POISE_ANKLE_L,
    POISE_HIP_R,
    POISE_KNEE_R,
    POISE_ANKLE_R,
    POISE_JOINT_COUNT
} poise_joint;

/* End sites: head top, hand tips, toes (their parents: head, wrists, ankles). */
typedef enum poise_end_site {
    POISE_END_HEAD = 0,
    POISE_END_HAND_L,
    POISE_END_HAND_R,
    POISE_END_TOE_L,
    POISE_END_TOE_R,
    POISE_END_COUNT
} poise_end_site;

/* Foot monitor points (paper section 4), per foot, in the ankle frame. */
typedef enum poise_monitor {
    POISE_MON_HEEL = 0,
    POISE_MON_BALL_INNER,
    POISE_MON_BALL_OUTER,
    POISE_MON_TOE,
    POISE_MON_PER_FOOT
} poise_monitor;

typedef enum poise_side { POISE_LEFT = 0, POISE_RIGHT = 1 } poise_side;

/* DOF indices into a 48-vector: root first, then joints in poise_joint order with
 * their axes in the order X, Y, Z (only the axes the joint has). */
enum {
    POISE_DOF_ROOT_TX = 0,
    POISE_DOF_ROOT_TY,
    POISE_DOF_ROOT_TZ,
    POISE_DOF_ROOT_RX,
    POISE_DOF_ROOT_RY,
    POISE_DOF_ROOT_RZ,
    POISE_DOF_ABDOMEN_X,
    POISE_DOF_ABDOMEN_Y,
    POISE_DOF_ABDOMEN_Z,
    POISE_DOF_CHEST_X,
    POISE_DOF_CHEST_Y,
    POISE_DOF_CHEST_Z,
    POISE_DOF_NECK_X,
    POISE_DOF_NECK_Y,
    POISE_DOF_NECK_Z,
    POISE_DOF_HEAD_X,
    POISE_DOF_HEAD_Y,
    POISE_DOF_HEAD_Z,
    POISE_DOF_COLLAR_L_Y,
    POISE_DOF_COLLAR_L_Z,
    POISE_DOF_SHOULDER_L_X,
    POISE_DOF_SHOULDER_L_Y,
    POISE_DOF_SHOULDER_L_Z,
    POISE_DOF_ELBOW_L_X,
    POISE_DOF_WRIST_L_X,
    POISE_DOF_WRIST_L_Y,
    POISE_DOF_WRIST_L_Z,
    POISE_DOF_COLLAR_R_Y,
    POISE_DOF_COLLAR_R_Z,
    POISE_DOF_SHOULDER_R_X,
    POISE_DOF_SHOULDER_R_Y,
    POISE_DOF_SHOULDER_R_Z,
    POISE_DOF_ELBOW_R_X,
    POISE_DOF_WRIST_R_X,
    POISE_DOF_WRIST_R_Y,
    POISE_DOF_WRIST_R_Z,
    POISE_DOF_HIP_L_X,
    POISE_DOF_HIP_L_Y,
    POISE_DOF_HIP_L_Z,
    POISE_DOF_KNEE_L_X,
    POISE_DOF_ANKLE_L_X,
    POISE_DOF_ANKLE_L_Z,
    POISE_DOF_HIP_R_X,
    POISE_DOF_HIP_R_Y,
    POISE_DOF_HIP_R_Z,
    POISE_DOF_KNEE_R_X,
    POISE_DOF_ANKLE_R_X,
    POISE_DOF_ANKLE_R_Z,
    POISE_DOF_COUNT /* 48 */
};
#define POISE_ANGLE_COUNT (POISE_DOF_COUNT - 6) /* 42 rotational joint DOFs */

/* A pose of the canonical body. angle[i] is DOF (i + 6), radians. */
typedef struct poise_pose {
    poise_vec3 root_pos; /* world position of the pelvis joint, metres */
    poise_quat root_rot; /* world orientation of the pelvis, unit quaternion */
    double angle[POISE_ANGLE_COUNT];
} poise_pose;

/* Segment masses and centres of mass (Dempster via Winter). Each segment hangs
 * off one joint's frame. */
typedef enum poise_segment {
    POISE_SEG_PELVIS = 0,
    POISE_SEG_ABDOMEN,
    POISE_SEG_THORAX,
    POISE_SEG_HEAD_NECK,
    POISE_SEG_UPPER_ARM_L,
    POISE_SEG_FOREARM_L,
    POISE_SEG_HAND_L,
    POISE_SEG_UPPER_ARM_R,
    POISE_SEG_FOREARM_R,
    POISE_SEG_HAND_R,
    POISE_SEG_THIGH_L,
    POISE_SEG_SHANK_L,
    POISE_SEG_FOOT_L,
    POISE_SEG_THIGH_R,
    POISE_SEG_SHANK_R,
    POISE_SEG_FOOT_R,
    POISE_SEGMENT_COUNT
} poise_segment;

/* A body: proportions and the quantities derived from them. Plain data; fill with
 * poise_body_init and adjust lengths with poise_body_set_length. */
typedef struct poise_body {
    double height;                             /* standing height, metres */
    double mass;                               /* kg (only ratios matter for the COM) */
    poise_vec3 offset[POISE_JOINT_COUNT];      /* rest offset of each joint from its parent,
                                                  parent frame; offset[PELVIS] is the rest
                                                  root position (feet on the floor) */
    poise_vec3 end_offset[POISE_END_COUNT];    /* end sites, in their parent's frame */
    poise_vec3 monitor[2][POISE_MON_PER_FOOT]; /* foot monitor points, ankle frame,
                                                  [side][point]; y is the floor depth */
    /* Mass model, derived by poise_body_update_mass: segment mass fraction (sums to
     * 1), the joint whose frame carries it, and its COM in that frame. */
    double seg_mass[POISE_SEGMENT_COUNT];
    int seg_joint[POISE_SEGMENT_COUNT];
    poise_vec3 seg_com[POISE_SEGMENT_COUNT];
} poise_body;

/* Bones whose length can be set (child joint or end site measured from its
 * parent). Left and right are separate so a fit may find asymmetry. */
typedef enum poise_bone {
    POISE_BONE_LUMBAR = 0, /* pelvis -> abdomen */
    POISE_BONE_SPINE,      /* abdomen -> chest */
    POISE_BONE_THORAX,     /* chest -> neck */
    POISE_BONE_NECK,       /* neck -> head */
    POISE_BONE_HEAD,       /* head -> head top */
    POISE_BONE_CLAVICLE_L,
    POISE_BONE_UPPER_ARM_L,
    POISE_BONE_FOREARM_L,
    POISE_BONE_HAND_L,
    POISE_BONE_CLAVICLE_R,
    POISE_BONE_UPPER_ARM_R,
    POISE_BONE_FOREARM_R,
    POISE_BONE_HAND_R,
    POISE_BONE_PELVIS_L, /* pelvis -> hip_l */
    POISE_BONE_THIGH_L,
    POISE_BONE_SHANK_L,
    POISE_BONE_FOOT_L, /* foot: ankle -> toe */
    POISE_BONE_PELVIS_R,
    POISE_BONE_THIGH_R,
    POISE_BONE_SHANK_R,
    POISE_BONE_FOOT_R,
    POISE_BONE_COUNT
} poise_bone;

/* ---- naming ---- */
const char *poise_joint_name(int joint);     /* "pelvis", "chest", "collar_l", ... */
int poise_joint_from_name(const char *name); /* -1 if unknown */
int poise_joint_parent(int joint);           /* -1 for pelvis */
const char *poise_end_site_name(int end);    /* "head_top", "hand_l", "toe_l", ... */
int poise_end_site_parent(int end);
const char *poise_dof_name(int dof);       /* "root.tx", "chest.x", "collar_r.z" */
int poise_dof_from_name(const char *name); /* -1 if unknown */
int poise_dof_joint(int dof);              /* joint owning a DOF (root DOFs: pelvis) */
int poise_dof_axis(int dof);               /* 0 = X, 1 = Y, 2 = Z */
/* First DOF of a joint and how many it has (pelvis: 0 and 6). */
int poise_joint_first_dof(int joint);
int poise_joint_dof_count(int joint);
/* Index of a joint's DOF about an axis, or -1 if the joint lacks it. */
int poise_joint_dof(int joint, int axis);
const char *poise_bone_name(int bone);
int poise_bone_from_name(const char *name); /* -1 if unknown */
const char *poise_segment_name(int segment);

/* Joint limits, radians (root DOFs: +-infinity). Anatomical ranges; used as
 * bounds by the fit and clamps by the solver. */
void poise_dof_limits(int dof, double *lo, double *hi);

/* ---- proportions ---- */
/* Standard proportions for a standing height (metres; Winter's anthropometric
 * ratios), mass 70 kg scaled by height^2. Returns 0, or -1 when height is not in
 * (0.3, 3.0) m or not finite. */
int poise_body_init(poise_body *body, double height, poise_error *err);
/* Length of a bone (metres). */
double poise_body_length(const poise_body *body, int bone);
/* Sets a bone's length, keeping its direction (and mirrored monitor points for the
 * foot). Recomputes the mass model. Returns -1 for a length <= 0 or not finite. */
int poise_body_set_length(poise_body *body, int bone, double length, poise_error *err);
/* Recomputes seg_* from the current offsets (called by init and set_length). */
void poise_body_update_mass(poise_body *body);
/* Standing height implied by the current offsets (floor to head top, rest pose). */
double poise_body_rest_height(const poise_body *body);

/* ---- poses ---- */
/* Rest pose: all angles 0, root at body->offset[PELVIS], identity orientation. */
void poise_pose_rest(const poise_body *body, poise_pose *pose);
/* Converts between a pose and its 48-DOF vector form; root rotation DOFs in the
 * vector are X, Y, Z rotation angles of a rotation vector (axis * angle) in the
 * world frame. */
void poise_pose_to_dofs(const poise_pose *pose, double dofs[POISE_DOF_COUNT]);
void poise_pose_from_dofs(poise_pose *pose, const double dofs[POISE_DOF_COUNT]);
/* Local rotation of a joint for a pose (pelvis: the root orientation). */
poise_quat poise_pose_joint_rotation(const poise_pose *pose, int joint);
/* Inverse: sets a joint's DOFs from a local rotation (projecting away axes it
 * lacks: the returned angles reproduce q exactly only for 3-DOF joints). For the
 * pelvis sets root_rot. */
void poise_pose_set_joint_rotation(poise_pose *pose, int joint, poise_quat q);

/* ---- forward kinematics ---- */
typedef struct poise_fk {
    poise_xform joint[POISE_JOINT_COUNT]; /* world frame of each joint */
    poise_vec3 end[POISE_END_COUNT];      /* world position of end sites */
    poise_vec3 monitor[2][POISE_MON_PER_FOOT];
} poise_fk;

/* World transforms of every joint, end site and monitor point. */
void poise_fk_compute(const poise_body *body, const poise_pose *pose, poise_fk *fk);

/* Jacobian of a world point rigidly attached to `joint` (given in world
 * coordinates at the current pose) with respect to the 48 DOFs: J is 3 x 48,
 * row-major (J[c * 48 + d] = d point_c / d dof_d). Only the DOFs of the joint's
 * ancestors (and itself) are non-zero. fk must be of the same pose. */
void poise_fk_jacobian(const poise_body *body, const poise_pose *pose, const poise_fk *fk,
                       int joint, poise_vec3 point, double *J);

/* ---- centre of mass and support ---- */
/* Whole-body COM (world, metres). */
poise_vec3 poise_body_com(const poise_body *body, const poise_fk *fk);
/* Jacobian of the COM (3 x 48, row-major). */
void poise_body_com_jacobian(const poise_body *body, const poise_pose *pose, const poise_fk *fk,
                             double *J);

/* Support polygon: the convex hull of the monitor points of the feet in contact
 * (in_contact[side]), projected on the floor. Vertices are (x, z) world pairs
 * stored in poise_vec2 as (.x = x, .y = z), counter-clockwise in that (x, z)
 * plane. Returns the vertex count (0 when no foot is in contact); hull must hold
 * 8 points. */
int poise_support_polygon(const poise_fk *fk, const int in_contact[2], poise_vec2 hull[8]);
/* Convex hull of n <= 64 points, counter-clockwise as above; returns the vertex
 * count (<= n). Collinear points are dropped. */
int poise_convex_hull(const poise_vec2 *pts, int n, poise_vec2 *hull);
/* Signed distance from p to the boundary of a convex polygon: negative inside,
 * positive outside (metres). A polygon of 1 or 2 vertices is a point or segment. */
double poise_polygon_signed_distance(const poise_vec2 *poly, int n, poise_vec2 p);

#ifdef __cplusplus
}
#endif
#endif
