/* Forward kinematics of the canonical body and Jacobians of attached points. */
#include <string.h>

#include "poise/body.h"

void poise_fk_compute(const poise_body *b, const poise_pose *pose, poise_fk *fk) {
    fk->joint[POISE_PELVIS].rot = pose->root_rot;
    fk->joint[POISE_PELVIS].pos = pose->root_pos;
    for (int j = 1; j < POISE_JOINT_COUNT; j++) {
        const poise_xform *P = &fk->joint[poise_joint_parent(j)];
        fk->joint[j].pos = poise_v3_add(P->pos, poise_quat_rotate(P->rot, b->offset[j]));
        fk->joint[j].rot = poise_quat_mul(P->rot, poise_pose_joint_rotation(pose, j));
    }
    for (int e = 0; e < POISE_END_COUNT; e++)
        fk->end[e] = poise_xform_apply(fk->joint[poise_end_site_parent(e)], b->end_offset[e]);
    for (int s = 0; s < 2; s++) {
        const poise_xform *A = &fk->joint[s ? POISE_ANKLE_R : POISE_ANKLE_L];
        for (int m = 0; m < POISE_MON_PER_FOOT; m++)
            fk->monitor[s][m] = poise_xform_apply(*A, b->monitor[s][m]);
    }
}

/* Adds axis x (point - origin) into column d of the 3 x 48 Jacobian. */
static void put_column(double *J, int d, poise_vec3 axis, poise_vec3 origin, poise_vec3 point) {
    poise_vec3 c = poise_v3_cross(axis, poise_v3_sub(point, origin));
    J[d] = c.x, J[POISE_DOF_COUNT + d] = c.y, J[2 * POISE_DOF_COUNT + d] = c.z;
}

void poise_fk_jacobian(const poise_body *b, const poise_pose *pose, const poise_fk *fk, int joint,
                       poise_vec3 point, double *J) {
    (void)b;
    memset(J, 0, sizeof(double) * 3 * POISE_DOF_COUNT);
    for (int j = joint; j > 0; j = poise_joint_parent(j)) {
        const poise_xform *P = &fk->joint[poise_joint_parent(j)];
        poise_vec3 origin = fk->joint[j].pos;
        /* R = Rz * Rx * Ry: the Z axis is the parent's, X is rotated by Rz, Y by Rz*Rx. */
        poise_quat acc = P->rot;
        static const int order[3] = {2, 0, 1};
        for (int k = 0; k < 3; k++) {
            int axis = order[k];
            int d = poise_joint_dof(j, axis);
            if (d < 0) continue;
            poise_vec3 e = {axis == 0, axis == 1, axis == 2};
            put_column(J, d, poise_quat_rotate(acc, e), origin, point);
            acc = poise_quat_mul(acc, poise_quat_about(axis, pose->angle[d - 6]));
        }
    }
    /* Root: translations, then world-axis rotations about the root position. */
    for (int k = 0; k < 3; k++) {
        J[k * POISE_DOF_COUNT + POISE_DOF_ROOT_TX + k] = 1.0;
        poise_vec3 e = {k == 0, k == 1, k == 2};
        put_column(J, POISE_DOF_ROOT_RX + k, e, pose->root_pos, point);
    }
}
