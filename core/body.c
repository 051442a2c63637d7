/* The canonical body (paper section 3): names, DOF layout, limits, proportions and
 * the Dempster/Winter mass model. Forward kinematics lives in core/fk.c, the COM
 * and support polygon in core/support.c. */
#include "poise/body.h"

#include <float.h>
#include <math.h>
#include <string.h>

static const char *const joint_names[POISE_JOINT_COUNT] = {
    "pelvis",  "abdomen", "chest",    "neck",       "head",    "collar_l", "shoulder_l",
    "elbow_l", "wrist_l", "collar_r", "shoulder_r", "elbow_r", "wrist_r",  "hip_l",
    "knee_l",  "ankle_l", "hip_r",    "knee_r",     "ankle_r"};

static const int joint_parent[POISE_JOINT_COUNT] = {-1,
                                                    POISE_PELVIS,
                                                    POISE_ABDOMEN,
                                                    POISE_CHEST,
                                                    POISE_NECK,
                                                    POISE_CHEST,
                                                    POISE_COLLAR_L,
                                                    POISE_SHOULDER_L,
                                                    POISE_ELBOW_L,
                                                    POISE_CHEST,
                                                    POISE_COLLAR_R,
                                                    POISE_SHOULDER_R,
                                                    POISE_ELBOW_R,
                                                    POISE_PELVIS,
                                                    POISE_HIP_L,
                                                    POISE_KNEE_L,
                                                    POISE_PELVIS,
                                                    POISE_HIP_R,
                                                    POISE_KNEE_R};

/* Axes of each joint's DOFs (bit 0 = X, bit 1 = Y, bit 2 = Z). */
static const int joint_axes[POISE_JOINT_COUNT] = {
    7, 7, 7, 7, 7, /* pelvis (rotation; plus 3 translations), abdomen, chest, neck, head */
    6, 7, 1, 7,    /* collar_l Y Z, shoulder_l, elbow_l X, wrist_l */
    6, 7, 1, 7,    /* right arm */
    7, 1, 5,       /* hip_l, knee_l X, ankle_l X Z */
    7, 1, 5};      /* right leg */

static const char *const end_names[POISE_END_COUNT] = {"head_top", "hand_l", "hand_r", "toe_l",
                                                       "toe_r"};
static const int end_parent[POISE_END_COUNT] = {POISE_HEAD, POISE_WRIST_L, POISE_WRIST_R,
                                                POISE_ANKLE_L, POISE_ANKLE_R};

static const char *const bone_names[POISE_BONE_COUNT] = {
    "lumbar",    "spine",   "thorax",     "neck",        "head",      "clavicle_l", "upper_arm_l",
    "forearm_l", "hand_l",  "clavicle_r", "upper_arm_r", "forearm_r", "hand_r",     "pelvis_l",
    "thigh_l",   "shank_l", "foot_l",     "pelvis_r",    "thigh_r",   "shank_r",    "foot_r"};

/* Bone -> the joint whose offset it is (or, for head/hand/foot, -1 - end site). */
static const int bone_target[POISE_BONE_COUNT] = {
    POISE_ABDOMEN,         POISE_CHEST,      POISE_NECK,    POISE_HEAD,
    -1 - POISE_END_HEAD,   POISE_SHOULDER_L, POISE_ELBOW_L, POISE_WRIST_L,
    -1 - POISE_END_HAND_L, POISE_SHOULDER_R, POISE_ELBOW_R, POISE_WRIST_R,
    -1 - POISE_END_HAND_R, POISE_HIP_L,      POISE_KNEE_L,  POISE_ANKLE_L,
    -1 - POISE_END_TOE_L,  POISE_HIP_R,      POISE_KNEE_R,  POISE_ANKLE_R,
    -1 - POISE_END_TOE_R};

static const char *const segment_names[POISE_SEGMENT_COUNT] = {
    "pelvis", "abdomen",     "thorax",    "head_neck", "upper_arm_l", "forearm_l",
    "hand_l", "upper_arm_r", "forearm_r", "hand_r",    "thigh_l",     "shank_l",
    "foot_l", "thigh_r",     "shank_r",   "foot_r"};

/* DOF tables built from joint_axes (computed once per call; tiny). */
typedef struct dof_table {
    int first[POISE_JOINT_COUNT], count[POISE_JOINT_COUNT];
    int joint[POISE_DOF_COUNT], axis[POISE_DOF_COUNT];
} dof_table;

static const dof_table *dofs(void) {
    /* Spelled out (checked against joint_axes by the body unit test) so that it
     * is a constant, not state initialised at run time. */
    static const dof_table t = {
        /* first */ {0, 6, 9, 12, 15, 18, 20, 23, 24, 27, 29, 32, 33, 36, 39, 40, 42, 45, 46},
        /* count */ {6, 3, 3, 3, 3, 2, 3, 1, 3, 2, 3, 1, 3, 3, 1, 2, 3, 1, 2},
        /* joint */ {0,  0,  0,  0,  0,  0,  1,  1,  1,  2,  2,  2,  3,  3,  3,  4,
                     4,  4,  5,  5,  6,  6,  6,  7,  8,  8,  8,  9,  9,  10, 10, 10,
                     11, 12, 12, 12, 13, 13, 13, 14, 15, 15, 16, 16, 16, 17, 18, 18},
        /* axis */ {0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 1, 2, 0, 1, 2, 0,
                    0, 1, 2, 1, 2, 0, 1, 2, 0, 0, 1, 2, 0, 1, 2, 0, 0, 2, 0, 1, 2, 0, 0, 2}};
    return &t;
}

const char *poise_joint_name(int joint) {
    return joint >= 0 && joint < POISE_JOINT_COUNT ? joint_names[joint] : "?";
}

int poise_joint_from_name(const char *name) {
    for (int j = 0; j < POISE_JOINT_COUNT; j++)
        if (!strcmp(joint_names[j], name)) return j;
    return -1;
}

int poise_joint_parent(int joint) {
    return joint >= 0 && joint < POISE_JOINT_COUNT ? joint_parent[joint] : -1;
}

const char *poise_end_site_name(int end) {
    return end >= 0 && end < POISE_END_COUNT ? end_names[end] : "?";
}

int poise_end_site_parent(int end) {
    return end >= 0 && end < POISE_END_COUNT ? end_parent[end] : -1;
}

const char *poise_bone_name(int bone) {
    return bone >= 0 && bone < POISE_BONE_COUNT ? bone_names[bone] : "?";
}

int poise_bone_from_name(const char *name) {
    for (int b = 0; b < POISE_BONE_COUNT; b++)
        if (!strcmp(bone_names[b], name)) return b;
    return -1;
}

const char *poise_segment_name(int segment) {
    return segment >= 0 && segment < POISE_SEGMENT_COUNT ? segment_names[segment] : "?";
}

int poise_joint_first_dof(int joint) {
    return dofs()->first[joint];
}
int poise_joint_dof_count(int joint) {
    return dofs()->count[joint];
}
int poise_dof_joint(int dof) {
    return dof >= 0 && dof < POISE_DOF_COUNT ? dofs()->joint[dof] : -1;
}
int poise_dof_axis(int dof) {
    return dof >= 0 && dof < POISE_DOF_COUNT ? dofs()->axis[dof] : -1;
}

int poise_joint_dof(int joint, int axis) {
    if (joint < 0 || joint >= POISE_JOINT_COUNT || axis < 0 || axis > 2) return -1;
    const dof_table *t = dofs();
    int first = t->first[joint], n = t->count[joint];
    if (joint == POISE_PELVIS) first = POISE_DOF_ROOT_RX, n = 3;
    for (int d = first; d < first + n; d++)
        if (t->axis[d] == axis) return d;
    return -1;
}

const char *poise_dof_name(int dof) {
    static const char *const names[POISE_DOF_COUNT] = {
        "root.tx",      "root.ty",      "root.tz",      "root.rx",    "root.ry",
        "root.rz",      "abdomen.x",    "abdomen.y",    "abdomen.z",  "chest.x",
        "chest.y",      "chest.z",      "neck.x",       "neck.y",     "neck.z",
        "head.x",       "head.y",       "head.z",       "collar_l.y", "collar_l.z",
        "shoulder_l.x", "shoulder_l.y", "shoulder_l.z", "elbow_l.x",  "wrist_l.x",
        "wrist_l.y",    "wrist_l.z",    "collar_r.y",   "collar_r.z", "shoulder_r.x",
        "shoulder_r.y", "shoulder_r.z", "elbow_r.x",    "wrist_r.x",  "wrist_r.y",
        "wrist_r.z",    "hip_l.x",      "hip_l.y",      "hip_l.z",    "knee_l.x",
        "ankle_l.x",    "ankle_l.z",    "hip_r.x",      "hip_r.y",    "hip_r.z",
        "knee_r.x",     "ankle_r.x",    "ankle_r.z"};
    return dof >= 0 && dof < POISE_DOF_COUNT ? names[dof] : "?";
}

int poise_dof_from_name(const char *name) {
    for (int d = 0; d < POISE_DOF_COUNT; d++)
        if (!strcmp(poise_dof_name(d), name)) return d;
    return -1;
}

/* Anatomical ranges in degrees, per DOF (lo, hi). Left and right mirror: for the
 * right side, Y and Z limits are negated and swapped. Sources: typical active
 * ranges of motion (AAOS), widened slightly so captured extremes fit. */
static void limits_deg(int dof, double *lo, double *hi) {
    int joint = poise_dof_joint(dof), axis = poise_dof_axis(dof);
    double l = -180, h = 180;
    int right = 0;
    switch (joint) {
    case POISE_ABDOMEN:
        if (axis == 0)
            l = -35, h = 60;
        else if (axis == 1)
            l = -40, h = 40;
        else
            l = -35, h = 35;
        break;
    case POISE_CHEST:
        if (axis == 0)
            l = -30, h = 50;
        else if (axis == 1)
            l = -40, h = 40;
        else
            l = -30, h = 30;
        break;
    case POISE_NECK:
        if (axis == 0)
            l = -50, h = 60;
        else if (axis == 1)
            l = -60, h = 60;
        else
            l = -40, h = 40;
        break;
    case POISE_HEAD:
        if (axis == 0)
            l = -50, h = 50;
        else if (axis == 1)
            l = -70, h = 70;
        else
            l = -40, h = 40;
        break;
    case POISE_COLLAR_R:
        right = 1; /* fall through */
    case POISE_COLLAR_L:
        if (axis == 1)
            l = -30, h = 30; /* protraction/retraction */
        else
            l = -15, h = 40; /* +Z raises the left shoulder */
        break;
    case POISE_SHOULDER_R:
        right = 1; /* fall through */
    case POISE_SHOULDER_L:
        if (axis == 0)
            l = -180, h = 70; /* -X lifts the arm forward */
        else if (axis == 1)
            l = -100, h = 100;
        else
            l = -40, h = 180; /* +Z abducts the left arm */
        break;
    case POISE_ELBOW_L:
    case POISE_ELBOW_R:
        l = -160, h = 5;
        break; /* -X flexes */
    case POISE_WRIST_R:
        right = 1; /* fall through */
    case POISE_WRIST_L:
        if (axis == 0)
            l = -90, h = 90;
        else if (axis == 1)
            l = -90, h = 90;
        else
            l = -40, h = 40;
        break;
    case POISE_HIP_R:
        right = 1; /* fall through */
    case POISE_HIP_L:
        if (axis == 0)
            l = -130, h = 40; /* -X flexes the hip (thigh forward) */
        else if (axis == 1)
            l = -50, h = 50;
        else
            l = -30, h = 60; /* +Z abducts the left leg */
        break;
    case POISE_KNEE_L:
    case POISE_KNEE_R:
        l = -5, h = 160;
        break; /* +X flexes */
    case POISE_ANKLE_R:
        right = 1; /* fall through */
    case POISE_ANKLE_L:
        if (axis == 0)
            l = -40, h = 60; /* +X plantarflexes */
        else
            l = -35, h = 35;
        break;
    default:
        break;
    }
    if (right && axis != 0) {
        double t = l;
        l = -h, h = -t;
    }
    *lo = l, *hi = h;
}

void poise_dof_limits(int dof, double *lo, double *hi) {
    if (dof < POISE_DOF_ROOT_RX + 3) {
        *lo = -INFINITY, *hi = INFINITY;
        return;
    }
    limits_deg(dof, lo, hi);
    *lo *= POISE_DEG, *hi *= POISE_DEG;
}

/* ---- proportions ---- */

/* Rest offsets as fractions of standing height H (Winter, "Biomechanics and Motor
 * Control of Human Movement", segment lengths as fractions of height: hip joint at
 * .530 H, knee .285 H, ankle .039 H, shoulder .818 H, upper arm .186 H, forearm
 * .146 H, hand .108 H, foot length .152 H, shoulder width .259 H). Spine joints are
 * placed at lumbar (L4/L5, .60 H), thoracolumbar (T12, .72 H), cervicothoracic
 * (C7, .82 H) and atlanto-occipital (.88 H) levels. */
int poise_body_init(poise_body *b, double H, poise_error *err) {
    if (!isfinite(H) || H <= 0.3 || H >= 3.0)
        return poise_error_set(err, "body height %g m is not a human height (expected 0.3-3 m)", H);
    memset(b, 0, sizeof *b);
    b->height = H;
    b->mass = 70.0 * (H / 1.75) * (H / 1.75);
    b->offset[POISE_PELVIS] = poise_v3(0, 0.560 * H, 0);
    b->offset[POISE_ABDOMEN] = poise_v3(0, 0.040 * H, -0.010 * H);
    b->offset[POISE_CHEST] = poise_v3(0, 0.120 * H, 0.005 * H);
    b->offset[POISE_NECK] = poise_v3(0, 0.100 * H, -0.005 * H);
    b->offset[POISE_HEAD] = poise_v3(0, 0.060 * H, 0.010 * H);
    b->end_offset[POISE_END_HEAD] = poise_v3(0, 0.120 * H, 0.0);
    for (int s = 0; s < 2; s++) {
        double sx = s == POISE_LEFT ? 1.0 : -1.0; /* +X is the character's left */
        int collar = s ? POISE_COLLAR_R : POISE_COLLAR_L;
        b->offset[collar] = poise_v3(sx * 0.020 * H, 0.085 * H, 0.010 * H);
        b->offset[collar + 1] = poise_v3(sx * 0.110 * H, 0.003 * H, -0.010 * H); /* shoulder */
        b->offset[collar + 2] = poise_v3(0, -0.186 * H, 0);                      /* elbow */
        b->offset[collar + 3] = poise_v3(0, -0.146 * H, 0);                      /* wrist */
        b->end_offset[s ? POISE_END_HAND_R : POISE_END_HAND_L] = poise_v3(0, -0.108 * H, 0);
        int hip = s ? POISE_HIP_R : POISE_HIP_L;
        b->offset[hip] = poise_v3(sx * 0.052 * H, -0.030 * H, 0);
        b->offset[hip + 1] = poise_v3(0, -0.245 * H, 0); /* knee */
        b->offset[hip + 2] = poise_v3(0, -0.246 * H, 0); /* ankle: .039 H above the floor */
        b->end_offset[s ? POISE_END_TOE_R : POISE_END_TOE_L] = poise_v3(0, -0.039 * H, 0.117 * H);
        /* Monitor points on the sole (y = floor), heel 0.035 H behind the ankle,
         * ball 0.085 H ahead, inner/outer edges of the ball .028 H either side. */
        double floor_y = -0.039 * H;
        b->monitor[s][POISE_MON_HEEL] = poise_v3(0, floor_y, -0.035 * H);
        b->monitor[s][POISE_MON_BALL_INNER] = poise_v3(-sx * 0.024 * H, floor_y, 0.085 * H);
        b->monitor[s][POISE_MON_BALL_OUTER] = poise_v3(sx * 0.030 * H, floor_y, 0.080 * H);
        b->monitor[s][POISE_MON_TOE] = poise_v3(0, floor_y, 0.117 * H);
    }
    poise_body_update_mass(b);
    return 0;
}

static poise_vec3 *bone_vec(poise_body *b, int bone) {
    int t = bone_target[bone];
    return t >= 0 ? &b->offset[t] : &b->end_offset[-1 - t];
}

double poise_body_length(const poise_body *b, int bone) {
    if (bone < 0 || bone >= POISE_BONE_COUNT) return 0;
    return poise_v3_norm(*bone_vec((poise_body *)b, bone));
}

int poise_body_set_length(poise_body *b, int bone, double length, poise_error *err) {
    if (bone < 0 || bone >= POISE_BONE_COUNT) return poise_error_set(err, "unknown bone %d", bone);
    if (!isfinite(length) || length <= 0)
        return poise_error_set(err, "bone %s: length %g m must be positive", bone_names[bone],
                               length);
    poise_vec3 *v = bone_vec(b, bone);
    double old = poise_v3_norm(*v);
    double k = old > 0 ? length / old : 1.0;
    *v = poise_v3_scale(*v, k);
    if (bone == POISE_BONE_FOOT_L || bone == POISE_BONE_FOOT_R) {
        /* The foot scales as a whole: the sole points follow the toe. */
        int s = bone == POISE_BONE_FOOT_R;
        for (int m = 0; m < POISE_MON_PER_FOOT; m++)
            b->monitor[s][m] = poise_v3_scale(b->monitor[s][m], k);
    }
    /* The root height keeps the feet on the floor when leg bones change. */
    if (bone == POISE_BONE_THIGH_L || bone == POISE_BONE_SHANK_L || bone == POISE_BONE_FOOT_L ||
        bone == POISE_BONE_PELVIS_L) {
        double drop = -(b->offset[POISE_HIP_L].y + b->offset[POISE_KNEE_L].y +
                        b->offset[POISE_ANKLE_L].y + b->monitor[0][POISE_MON_HEEL].y);
        b->offset[POISE_PELVIS].y = drop;
    }
    poise_body_update_mass(b);
    return 0;
}

double poise_body_rest_height(const poise_body *b) {
    double top = b->offset[POISE_PELVIS].y;
    for (int j = POISE_ABDOMEN; j <= POISE_HEAD; j++)
        top += b->offset[j].y;
    return top + b->end_offset[POISE_END_HEAD].y;
}

/* Winter's table: mass fraction and COM position from the proximal end. */
void poise_body_update_mass(poise_body *b) {
    typedef struct {
        int seg, joint;
        double mass, com;
        poise_vec3 distal; /* proximal is the joint origin */
    } row;
    for (int s = 0; s < 2; s++) {
        int sh = s ? POISE_SHOULDER_R : POISE_SHOULDER_L;
        int hip = s ? POISE_HIP_R : POISE_HIP_L;
        int off = s ? 3 : 0, loff = s ? 3 : 0;
        row arm[3] = {{POISE_SEG_UPPER_ARM_L + off, sh, 0.028, 0.436, b->offset[sh + 1]},
                      {POISE_SEG_FOREARM_L + off, sh + 1, 0.016, 0.430, b->offset[sh + 2]},
                      {POISE_SEG_HAND_L + off, sh + 2, 0.006, 0.506,
                       b->end_offset[s ? POISE_END_HAND_R : POISE_END_HAND_L]}};
        row leg[2] = {{POISE_SEG_THIGH_L + loff, hip, 0.100, 0.433, b->offset[hip + 1]},
                      {POISE_SEG_SHANK_L + loff, hip + 1, 0.0465, 0.433, b->offset[hip + 2]}};
        for (int i = 0; i < 3; i++) {
            b->seg_mass[arm[i].seg] = arm[i].mass;
            b->seg_joint[arm[i].seg] = arm[i].joint;
            b->seg_com[arm[i].seg] = poise_v3_scale(arm[i].distal, arm[i].com);
        }
        for (int i = 0; i < 2; i++) {
            b->seg_mass[leg[i].seg] = leg[i].mass;
            b->seg_joint[leg[i].seg] = leg[i].joint;
            b->seg_com[leg[i].seg] = poise_v3_scale(leg[i].distal, leg[i].com);
        }
        /* Foot: half way between heel and toe, at ankle-to-sole mid height. */
        int foot = s ? POISE_SEG_FOOT_R : POISE_SEG_FOOT_L;
        poise_vec3 heel = b->monitor[s][POISE_MON_HEEL], toe = b->monitor[s][POISE_MON_TOE];
        poise_vec3 mid = poise_v3_lerp(heel, toe, 0.5);
        mid.y *= 0.5;
        b->seg_mass[foot] = 0.0145;
        b->seg_joint[foot] = hip + 2;
        b->seg_com[foot] = mid;
    }
    /* Trunk (Winter): thorax C7 -> T12, COM .82 from C7; abdomen T12 -> L4/L5,
     * .44 from T12; pelvis L4/L5 -> greater trochanter, .105 from L4/L5; head and
     * neck COM at the ear canal, about a third of the way up the head. */
    poise_vec3 neck = b->offset[POISE_NECK];      /* chest -> C7 */
    poise_vec3 chest = b->offset[POISE_CHEST];    /* abdomen -> T12 */
    poise_vec3 lumbar = b->offset[POISE_ABDOMEN]; /* pelvis -> L4/L5 */
    b->seg_mass[POISE_SEG_THORAX] = 0.216;
    b->seg_joint[POISE_SEG_THORAX] = POISE_CHEST;
    b->seg_com[POISE_SEG_THORAX] = poise_v3_scale(neck, 1.0 - 0.82);
    b->seg_mass[POISE_SEG_ABDOMEN] = 0.139;
    b->seg_joint[POISE_SEG_ABDOMEN] = POISE_ABDOMEN;
    b->seg_com[POISE_SEG_ABDOMEN] = poise_v3_scale(chest, 1.0 - 0.44);
    b->seg_mass[POISE_SEG_PELVIS] = 0.142;
    b->seg_joint[POISE_SEG_PELVIS] = POISE_PELVIS;
    double troch = 0.5 * (b->offset[POISE_HIP_L].y + b->offset[POISE_HIP_R].y);
    b->seg_com[POISE_SEG_PELVIS] =
        poise_v3(0, lumbar.y + 0.105 * (troch - lumbar.y), lumbar.z * 0.9);
    b->seg_mass[POISE_SEG_HEAD_NECK] = 0.081;
    b->seg_joint[POISE_SEG_HEAD_NECK] = POISE_HEAD;
    b->seg_com[POISE_SEG_HEAD_NECK] = poise_v3_scale(b->end_offset[POISE_END_HEAD], 0.33);
}

/* ---- poses ---- */

void poise_pose_rest(const poise_body *b, poise_pose *pose) {
    memset(pose, 0, sizeof *pose);
    pose->root_pos = b->offset[POISE_PELVIS];
    pose->root_rot = poise_quat_identity();
}

/* Rotation vector <-> quaternion for the root's DOF-vector form. */
static poise_vec3 quat_to_rotvec(poise_quat q) {
    if (q.w < 0) q.w = -q.w, q.x = -q.x, q.y = -q.y, q.z = -q.z;
    double s = sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
    if (s < 1e-12) return poise_v3(2 * q.x, 2 * q.y, 2 * q.z);
    double angle = 2.0 * atan2(s, q.w);
    return poise_v3(q.x / s * angle, q.y / s * angle, q.z / s * angle);
}

static poise_quat rotvec_to_quat(poise_vec3 v) {
    double a = poise_v3_norm(v);
    if (a < 1e-12) {
        poise_quat q = {1, 0.5 * v.x, 0.5 * v.y, 0.5 * v.z};
        return poise_quat_normalize(q);
    }
    return poise_quat_axis_angle(poise_v3_scale(v, 1.0 / a), a);
}

void poise_pose_to_dofs(const poise_pose *pose, double d[POISE_DOF_COUNT]) {
    d[0] = pose->root_pos.x, d[1] = pose->root_pos.y, d[2] = pose->root_pos.z;
    poise_vec3 r = quat_to_rotvec(pose->root_rot);
    d[3] = r.x, d[4] = r.y, d[5] = r.z;
    memcpy(d + 6, pose->angle, sizeof pose->angle);
}

void poise_pose_from_dofs(poise_pose *pose, const double d[POISE_DOF_COUNT]) {
    pose->root_pos = poise_v3(d[0], d[1], d[2]);
    pose->root_rot = rotvec_to_quat(poise_v3(d[3], d[4], d[5]));
    memcpy(pose->angle, d + 6, sizeof pose->angle);
}

poise_quat poise_pose_joint_rotation(const poise_pose *pose, int joint) {
    if (joint == POISE_PELVIS) return pose->root_rot;
    const dof_table *t = dofs();
    double a[3] = {0, 0, 0};
    for (int d = t->first[joint]; d < t->first[joint] + t->count[joint]; d++)
        a[t->axis[d]] = pose->angle[d - 6];
    /* R = Rz * Rx * Ry; missing axes contribute identity. */
    poise_quat q = poise_quat_identity();
    if (a[2] != 0) q = poise_quat_about(2, a[2]);
    if (a[0] != 0) q = poise_quat_mul(q, poise_quat_about(0, a[0]));
    if (a[1] != 0) q = poise_quat_mul(q, poise_quat_about(1, a[1]));
    return q;
}

void poise_pose_set_joint_rotation(poise_pose *pose, int joint, poise_quat q) {
    if (joint == POISE_PELVIS) {
        pose->root_rot = poise_quat_normalize(q);
        return;
    }
    const dof_table *t = dofs();
    int mask = joint_axes[joint];
    double a[3];
    if (mask == 7) {
        poise_quat_to_euler(q, POISE_ORDER_ZXY, a); /* a = (z, x, y) */
        double z = a[0], x = a[1], y = a[2];
        a[0] = x, a[1] = y, a[2] = z;
    } else if (mask == 1) {
        /* Hinge: the swing-twist twist about X. */
        poise_quat n = poise_quat_normalize(q);
        a[0] = 2.0 * atan2(n.x, n.w);
        if (a[0] > POISE_PI) a[0] -= 2 * POISE_PI;
        if (a[0] < -POISE_PI) a[0] += 2 * POISE_PI;
        a[1] = a[2] = 0;
    } else if (mask == 6) { /* Rz * Ry: decompose as ZYX with the X factor dropped */
        double e[3];
        poise_quat_to_euler(q, POISE_ORDER_ZYX, e);
        a[2] = e[0], a[1] = e[1], a[0] = 0;
    } else { /* mask == 5: Rz * Rx, ZXY with Y dropped */
        double e[3];
        poise_quat_to_euler(q, POISE_ORDER_ZXY, e);
        a[2] = e[0], a[0] = e[1], a[1] = 0;
    }
    for (int d = t->first[joint]; d < t->first[joint] + t->count[joint]; d++)
        pose->angle[d - 6] = a[t->axis[d]];
}
