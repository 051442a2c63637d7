/* Small 3-D math: vectors, quaternions, 3x3 matrices, rigid transforms.
 *
 * Conventions (used everywhere in poise):
 * - Units are metres and radians. World frame: right-handed, Y up, the character
 *   faces +Z, +X is the character's left, the floor is y = 0 (paper section 3).
 * - Rotations are active and act on column vectors: v' = R v. A product A*B applies
 *   B first, then A. A joint's local rotation maps child-frame vectors into the
 *   parent frame.
 * - poise_quat is a Hamilton unit quaternion (w, x, y, z); rotate(q, v) = q v q*.
 * - poise_mat3 is row-major: m[3*r + c].
 * - poise_xform is a rigid transform (rotation, then translation):
 *   p_parent = rot * p_local + pos.
 * - Euler orders name the BVH channel order: POISE_ORDER_ZXY means the channels
 *   "Zrotation Xrotation Yrotation" and R = Rz * Rx * Ry (BVH semantics).
 * All functions are pure and inline; none fails. */
#ifndef POISE_MATH_H
#define POISE_MATH_H

#include <math.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef POISE_PI
#define POISE_PI 3.14159265358979323846
#endif
#define POISE_DEG (POISE_PI / 180.0) /* multiply degrees by this to get radians */

typedef struct poise_vec2 {
    double x, y;
} poise_vec2;

typedef struct poise_vec3 {
    double x, y, z;
} poise_vec3;

typedef struct poise_quat {
    double w, x, y, z;
} poise_quat;

typedef struct poise_mat3 {
    double m[9];
} poise_mat3;

typedef struct poise_xform {
    poise_quat rot;
    poise_vec3 pos;
} poise_xform;

/* Axis index: 0 = X, 1 = Y, 2 = Z. */
typedef enum poise_axis { POISE_AXIS_X = 0, POISE_AXIS_Y = 1, POISE_AXIS_Z = 2 } poise_axis;

/* The six Euler orders, named by BVH channel order (first letter = first channel =
 * leftmost factor). R = R_first * R_second * R_third. */
typedef enum poise_euler_order {
    POISE_ORDER_XYZ,
    POISE_ORDER_XZY,
    POISE_ORDER_YXZ,
    POISE_ORDER_YZX,
    POISE_ORDER_ZXY,
    POISE_ORDER_ZYX
} poise_euler_order;

/* ---- vec3 ---- */
static inline poise_vec3 poise_v3(double x, double y, double z) {
    poise_vec3 v = {x, y, z};
    return v;
}
static inline poise_vec3 poise_v3_add(poise_vec3 a, poise_vec3 b) {
    return poise_v3(a.x + b.x, a.y + b.y, a.z + b.z);
}
static inline poise_vec3 poise_v3_sub(poise_vec3 a, poise_vec3 b) {
    return poise_v3(a.x - b.x, a.y - b.y, a.z - b.z);
}
static inline poise_vec3 poise_v3_scale(poise_vec3 a, double s) {
    return poise_v3(a.x * s, a.y * s, a.z * s);
}
/* a + b * s */
static inline poise_vec3 poise_v3_madd(poise_vec3 a, poise_vec3 b, double s) {
    return poise_v3(a.x + b.x * s, a.y + b.y * s, a.z + b.z * s);
}
static inline double poise_v3_dot(poise_vec3 a, poise_vec3 b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
static inline poise_vec3 poise_v3_cross(poise_vec3 a, poise_vec3 b) {
    return poise_v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline double poise_v3_norm(poise_vec3 a) {
    return sqrt(poise_v3_dot(a, a));
}
static inline double poise_v3_dist(poise_vec3 a, poise_vec3 b) {
    return poise_v3_norm(poise_v3_sub(a, b));
}
/* Unit vector along a; returns a unchanged when its length is below 1e-300. */
static inline poise_vec3 poise_v3_normalize(poise_vec3 a) {
    double n = poise_v3_norm(a);
    return n > 1e-300 ? poise_v3_scale(a, 1.0 / n) : a;
}
static inline poise_vec3 poise_v3_lerp(poise_vec3 a, poise_vec3 b, double t) {
    return poise_v3(a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t, a.z + (b.z - a.z) * t);
}
static inline double poise_v3_get(poise_vec3 v, int axis) {
    return axis == 0 ? v.x : axis == 1 ? v.y : v.z;
}

/* ---- quaternions ---- */
static inline poise_quat poise_quat_identity(void) {
    poise_quat q = {1, 0, 0, 0};
    return q;
}
static inline poise_quat poise_quat_mul(poise_quat a, poise_quat b) {
    poise_quat q = {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
                    a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                    a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
                    a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
    return q;
}
static inline poise_quat poise_quat_conj(poise_quat a) {
    poise_quat q = {a.w, -a.x, -a.y, -a.z};
    return q;
}
static inline poise_quat poise_quat_normalize(poise_quat a) {
    double n = sqrt(a.w * a.w + a.x * a.x + a.y * a.y + a.z * a.z);
    if (n < 1e-300) return poise_quat_identity();
    poise_quat q = {a.w / n, a.x / n, a.y / n, a.z / n};
    return q;
}
/* Rotation by angle (radians, right-hand rule) about a unit axis. */
static inline poise_quat poise_quat_axis_angle(poise_vec3 axis, double angle) {
    double s = sin(0.5 * angle);
    poise_quat q = {cos(0.5 * angle), axis.x * s, axis.y * s, axis.z * s};
    return q;
}
/* Rotation about a principal axis (0 = X, 1 = Y, 2 = Z). */
static inline poise_quat poise_quat_about(int axis, double angle) {
    double s = sin(0.5 * angle), c = cos(0.5 * angle);
    poise_quat q = {c, axis == 0 ? s : 0, axis == 1 ? s : 0, axis == 2 ? s : 0};
    return q;
}
static inline poise_vec3 poise_quat_rotate(poise_quat q, poise_vec3 v) {
    /* v' = v + 2w (u x v) + 2 u x (u x v), u = (x, y, z) */
    poise_vec3 u = {q.x, q.y, q.z};
    poise_vec3 t = poise_v3_scale(poise_v3_cross(u, v), 2.0);
    return poise_v3_add(poise_v3_madd(v, t, q.w), poise_v3_cross(u, t));
}
static inline double poise_quat_dot(poise_quat a, poise_quat b) {
    return a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
}
/* Angle (radians, 0..pi) of the rotation taking a to b. */
static inline double poise_quat_angle_between(poise_quat a, poise_quat b) {
    /* atan2 of the relative rotation's vector part: acos loses half the digits
     * near identity. */
    poise_quat r = poise_quat_mul(poise_quat_conj(a), b);
    double s = sqrt(r.x * r.x + r.y * r.y + r.z * r.z);
    return 2.0 * atan2(s, fabs(r.w));
}
/* Shortest rotation taking unit vector a onto unit vector b. */
static inline poise_quat poise_quat_from_to(poise_vec3 a, poise_vec3 b) {
    double d = poise_v3_dot(a, b);
    if (d < -1.0 + 1e-12) { /* opposite: any perpendicular axis */
        poise_vec3 p = poise_v3_cross(poise_v3(1, 0, 0), a);
        if (poise_v3_norm(p) < 1e-6) p = poise_v3_cross(poise_v3(0, 1, 0), a);
        return poise_quat_axis_angle(poise_v3_normalize(p), POISE_PI);
    }
    poise_vec3 c = poise_v3_cross(a, b);
    poise_quat q = {1.0 + d, c.x, c.y, c.z};
    return poise_quat_normalize(q);
}
/* Spherical linear interpolation along the shorter arc. */
static inline poise_quat poise_quat_slerp(poise_quat a, poise_quat b, double t) {
    double d = poise_quat_dot(a, b);
    if (d < 0) {
        b.w = -b.w, b.x = -b.x, b.y = -b.y, b.z = -b.z;
        d = -d;
    }
    double wa, wb;
    if (d > 0.9995) {
        wa = 1 - t, wb = t;
    } else {
        double th = acos(d), s = sin(th);
        wa = sin((1 - t) * th) / s, wb = sin(t * th) / s;
    }
    poise_quat q = {wa * a.w + wb * b.w, wa * a.x + wb * b.x, wa * a.y + wb * b.y,
                    wa * a.z + wb * b.z};
    return poise_quat_normalize(q);
}

/* ---- 3x3 matrices ---- */
static inline poise_mat3 poise_mat3_identity(void) {
    poise_mat3 r = {{1, 0, 0, 0, 1, 0, 0, 0, 1}};
    return r;
}
static inline poise_mat3 poise_mat3_mul(poise_mat3 a, poise_mat3 b) {
    poise_mat3 r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r.m[3 * i + j] =
                a.m[3 * i] * b.m[j] + a.m[3 * i + 1] * b.m[3 + j] + a.m[3 * i + 2] * b.m[6 + j];
    return r;
}
static inline poise_vec3 poise_mat3_apply(poise_mat3 a, poise_vec3 v) {
    return poise_v3(a.m[0] * v.x + a.m[1] * v.y + a.m[2] * v.z,
                    a.m[3] * v.x + a.m[4] * v.y + a.m[5] * v.z,
                    a.m[6] * v.x + a.m[7] * v.y + a.m[8] * v.z);
}
static inline poise_mat3 poise_mat3_transpose(poise_mat3 a) {
    poise_mat3 r = {{a.m[0], a.m[3], a.m[6], a.m[1], a.m[4], a.m[7], a.m[2], a.m[5], a.m[8]}};
    return r;
}
static inline poise_mat3 poise_quat_to_mat3(poise_quat q) {
    double w = q.w, x = q.x, y = q.y, z = q.z;
    poise_mat3 r = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                     2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                     2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    return r;
}
/* Rotation matrix (orthonormal, det +1) to unit quaternion with w >= 0. */
static inline poise_quat poise_mat3_to_quat(poise_mat3 a) {
    const double *m = a.m;
    double tr = m[0] + m[4] + m[8];
    poise_quat q;
    if (tr > 0) {
        double s = sqrt(tr + 1.0) * 2;
        q.w = 0.25 * s, q.x = (m[7] - m[5]) / s, q.y = (m[2] - m[6]) / s, q.z = (m[3] - m[1]) / s;
    } else if (m[0] > m[4] && m[0] > m[8]) {
        double s = sqrt(1.0 + m[0] - m[4] - m[8]) * 2;
        q.w = (m[7] - m[5]) / s, q.x = 0.25 * s, q.y = (m[1] + m[3]) / s, q.z = (m[2] + m[6]) / s;
    } else if (m[4] > m[8]) {
        double s = sqrt(1.0 + m[4] - m[0] - m[8]) * 2;
        q.w = (m[2] - m[6]) / s, q.x = (m[1] + m[3]) / s, q.y = 0.25 * s, q.z = (m[5] + m[7]) / s;
    } else {
        double s = sqrt(1.0 + m[8] - m[0] - m[4]) * 2;
        q.w = (m[3] - m[1]) / s, q.x = (m[2] + m[6]) / s, q.y = (m[5] + m[7]) / s, q.z = 0.25 * s;
    }
    if (q.w < 0) q.w = -q.w, q.x = -q.x, q.y = -q.y, q.z = -q.z;
    return poise_quat_normalize(q);
}

/* ---- rigid transforms ---- */
static inline poise_xform poise_xform_identity(void) {
    poise_xform t = {{1, 0, 0, 0}, {0, 0, 0}};
    return t;
}
/* a * b: apply b, then a (parent * child). */
static inline poise_xform poise_xform_mul(poise_xform a, poise_xform b) {
    poise_xform t;
    t.rot = poise_quat_mul(a.rot, b.rot);
    t.pos = poise_v3_add(poise_quat_rotate(a.rot, b.pos), a.pos);
    return t;
}
static inline poise_vec3 poise_xform_apply(poise_xform a, poise_vec3 p) {
    return poise_v3_add(poise_quat_rotate(a.rot, p), a.pos);
}
static inline poise_xform poise_xform_inverse(poise_xform a) {
    poise_xform t;
    t.rot = poise_quat_conj(a.rot);
    t.pos = poise_v3_scale(poise_quat_rotate(t.rot, a.pos), -1.0);
    return t;
}

/* ---- Euler angles (BVH) ---- */
/* The three axes of an order, first channel first. */
static inline void poise_euler_axes(poise_euler_order order, int axes[3]) {
    static const int table[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                    {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    axes[0] = table[order][0], axes[1] = table[order][1], axes[2] = table[order][2];
}
/* R = R_a0(angles[0]) * R_a1(angles[1]) * R_a2(angles[2]), angles in radians, in
 * channel order. */
static inline poise_quat poise_quat_from_euler(poise_euler_order order, const double angles[3]) {
    int ax[3];
    poise_euler_axes(order, ax);
    return poise_quat_mul(
        poise_quat_mul(poise_quat_about(ax[0], angles[0]), poise_quat_about(ax[1], angles[1])),
        poise_quat_about(ax[2], angles[2]));
}

/* Inverse of poise_quat_from_euler: angles (radians, channel order) with the
 * middle angle in [-pi/2, pi/2] and the others in (-pi, pi]. At gimbal lock the
 * third angle is set to 0. Defined in core/math.c. */
void poise_quat_to_euler(poise_quat q, poise_euler_order order, double angles[3]);

/* Same, choosing among the two equivalent solutions (and the 2*pi wraps of each
 * angle) the one closest to `near` (radians, channel order): keeps Euler curves
 * continuous across frames. */
void poise_quat_to_euler_near(poise_quat q, poise_euler_order order, const double near[3],
                              double angles[3]);

#ifdef __cplusplus
}
#endif
#endif
