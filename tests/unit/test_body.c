/* The canonical body: DOF layout, proportions, FK invariants, Jacobians against
 * finite differences, COM and support polygon, Euler conversions. */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/body.h"

static double urand(unsigned *s) {
    *s = *s * 1664525u + 1013904223u;
    return (*s >> 8) / 16777216.0;
}

static void random_pose(const poise_body *b, poise_pose *p, unsigned *seed, double scale) {
    poise_pose_rest(b, p);
    for (int d = 6; d < POISE_DOF_COUNT; d++) {
        double lo, hi;
        poise_dof_limits(d, &lo, &hi);
        double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo) * scale;
        p->angle[d - 6] = mid + (2 * urand(seed) - 1) * half;
    }
    poise_vec3 axis =
        poise_v3_normalize(poise_v3(urand(seed) - .5, urand(seed) - .5, urand(seed) - .5));
    p->root_rot = poise_quat_axis_angle(axis, 2 * urand(seed));
    p->root_pos = poise_v3(urand(seed), 1 + urand(seed), urand(seed));
}

static void test_layout(void) {
    CHECK(POISE_DOF_COUNT == 48, "48 DOFs, got %d", POISE_DOF_COUNT);
    for (int b = 0; b < POISE_BONE_COUNT; b++)
        CHECK(poise_bone_from_name(poise_bone_name(b)) == b, "bone name %s", poise_bone_name(b));
    CHECK(poise_bone_from_name("tail") == -1, "an unknown bone name gives -1");
    int total = 0;
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        total += poise_joint_dof_count(j);
        CHECK(poise_joint_from_name(poise_joint_name(j)) == j, "joint name %s",
              poise_joint_name(j));
        for (int d = poise_joint_first_dof(j);
             d < poise_joint_first_dof(j) + poise_joint_dof_count(j); d++) {
            CHECK(poise_dof_joint(d) == j, "dof %d belongs to %s", d, poise_joint_name(j));
            /* The name is "<joint>.<axis>" (root: "root.t?/r?"). */
            char want[64];
            if (j == POISE_PELVIS)
                snprintf(want, sizeof want, "root.%c%c", d < 3 ? 't' : 'r',
                         "xyz"[poise_dof_axis(d)]);
            else
                snprintf(want, sizeof want, "%s.%c", poise_joint_name(j), "xyz"[poise_dof_axis(d)]);
            CHECK(!strcmp(want, poise_dof_name(d)), "dof %d named %s, want %s", d,
                  poise_dof_name(d), want);
            CHECK(poise_dof_from_name(poise_dof_name(d)) == d, "dof name lookup %s",
                  poise_dof_name(d));
        }
    }
    CHECK(total == 48, "DOFs per joint add to 48, got %d", total);
    CHECK(poise_joint_dof(POISE_COLLAR_L, 0) == -1, "collar has no X");
    CHECK(poise_joint_dof(POISE_ANKLE_R, 2) == POISE_DOF_ANKLE_R_Z, "ankle_r.z index");
    CHECK(poise_joint_dof(POISE_ELBOW_L, 0) == POISE_DOF_ELBOW_L_X, "elbow_l.x index");
    for (int d = 6; d < POISE_DOF_COUNT; d++) {
        double lo, hi;
        poise_dof_limits(d, &lo, &hi);
        CHECK(lo < 0 + 1e-9 || hi > 0, "%s limits", poise_dof_name(d));
        CHECK(lo <= 0 && hi >= 0, "%s: rest (0) inside its limits [%g, %g]", poise_dof_name(d), lo,
              hi);
    }
}

static void test_proportions(void) {
    poise_body b;
    poise_error err;
    CHECK(poise_body_init(&b, 0.1, &err) != 0, "tiny height refused");
    CHECK(poise_body_init(&b, NAN, &err) != 0, "NaN height refused");
    CHECK(poise_body_init(&b, 1.80, &err) == 0, "%s", err.message);
    CHECK_NEAR(poise_body_rest_height(&b), 1.80, 1e-9, "rest height = H");
    poise_pose p;
    poise_fk fk;
    poise_pose_rest(&b, &p);
    poise_fk_compute(&b, &p, &fk);
    CHECK_NEAR(fk.end[POISE_END_HEAD].y, 1.80, 1e-9, "head top at H in the rest pose");
    for (int s = 0; s < 2; s++)
        for (int m = 0; m < POISE_MON_PER_FOOT; m++)
            CHECK_NEAR(fk.monitor[s][m].y, 0.0, 1e-9, "monitor points on the floor");
    CHECK(fk.joint[POISE_SHOULDER_L].pos.x > 0.1 && fk.joint[POISE_SHOULDER_R].pos.x < -0.1,
          "left is +X");
    CHECK(fk.end[POISE_END_TOE_L].z > fk.joint[POISE_ANKLE_L].pos.z, "feet point +Z");
    double msum = 0;
    for (int s = 0; s < POISE_SEGMENT_COUNT; s++)
        msum += b.seg_mass[s];
    CHECK_NEAR(msum, 1.0, 1e-9, "Dempster/Winter mass fractions sum to 1");
    CHECK(poise_body_set_length(&b, POISE_BONE_THIGH_L, 0.5, &err) == 0, "%s", err.message);
    CHECK_NEAR(poise_body_length(&b, POISE_BONE_THIGH_L), 0.5, 1e-12, "set length");
    CHECK(poise_body_set_length(&b, POISE_BONE_THIGH_L, -1, &err) != 0, "negative length refused");
}

static void test_fk_invariants(void) {
    poise_body b;
    poise_body_init(&b, 1.70, NULL);
    unsigned seed = 7;
    double maxdev = 0;
    double rest_len[POISE_JOINT_COUNT];
    for (int j = 1; j < POISE_JOINT_COUNT; j++)
        rest_len[j] = poise_v3_norm(b.offset[j]);
    for (int it = 0; it < 200; it++) {
        poise_pose p;
        poise_fk fk;
        random_pose(&b, &p, &seed, 1.0);
        poise_fk_compute(&b, &p, &fk);
        for (int j = 1; j < POISE_JOINT_COUNT; j++) {
            double L = poise_v3_dist(fk.joint[j].pos, fk.joint[poise_joint_parent(j)].pos);
            if (fabs(L - rest_len[j]) > maxdev) maxdev = fabs(L - rest_len[j]);
        }
    }
    check_note("bone length deviation over 200 random poses: %.3g m", maxdev);
    CHECK(maxdev < 1e-12, "bone lengths constant (%.3g)", maxdev);
}

static void test_jacobian(void) {
    poise_body b;
    poise_body_init(&b, 1.75, NULL);
    unsigned seed = 11;
    double worst = 0;
    for (int it = 0; it < 20; it++) {
        poise_pose p;
        poise_fk fk;
        random_pose(&b, &p, &seed, 0.6);
        poise_fk_compute(&b, &p, &fk);
        for (int joint = 0; joint < POISE_JOINT_COUNT; joint++) {
            poise_vec3 local = poise_v3(0.03, -0.05, 0.02);
            poise_vec3 pt = poise_xform_apply(fk.joint[joint], local);
            double J[3 * 48];
            poise_fk_jacobian(&b, &p, &fk, joint, pt, J);
            for (int d = 0; d < 48; d++) {
                const double h = 1e-6;
                poise_pose q = p;
                if (d < 3) {
                    double *c = d == 0 ? &q.root_pos.x : d == 1 ? &q.root_pos.y : &q.root_pos.z;
                    *c += h;
                } else if (d < 6) {
                    q.root_rot = poise_quat_mul(poise_quat_about(d - 3, h), p.root_rot);
                } else {
                    q.angle[d - 6] += h;
                }
                poise_fk fq;
                poise_fk_compute(&b, &q, &fq);
                poise_vec3 pq = poise_xform_apply(fq.joint[joint], local);
                double fd[3] = {(pq.x - pt.x) / h, (pq.y - pt.y) / h, (pq.z - pt.z) / h};
                for (int c = 0; c < 3; c++) {
                    double e = fabs(fd[c] - J[c * 48 + d]);
                    if (e > worst) worst = e;
                }
            }
        }
    }
    check_note("point Jacobian vs finite differences: max error %.3g", worst);
    CHECK(worst < 1e-5, "Jacobian matches finite differences (%.3g)", worst);

    /* COM Jacobian. */
    poise_pose p;
    poise_fk fk;
    random_pose(&b, &p, &seed, 0.5);
    poise_fk_compute(&b, &p, &fk);
    double J[3 * 48];
    poise_body_com_jacobian(&b, &p, &fk, J);
    poise_vec3 c0 = poise_body_com(&b, &fk);
    double cw = 0;
    for (int d = 6; d < 48; d++) {
        poise_pose q = p;
        q.angle[d - 6] += 1e-6;
        poise_fk fq;
        poise_fk_compute(&b, &q, &fq);
        poise_vec3 c1 = poise_body_com(&b, &fq);
        double fd[3] = {(c1.x - c0.x) / 1e-6, (c1.y - c0.y) / 1e-6, (c1.z - c0.z) / 1e-6};
        for (int c = 0; c < 3; c++)
            if (fabs(fd[c] - J[c * 48 + d]) > cw) cw = fabs(fd[c] - J[c * 48 + d]);
    }
    check_note("COM Jacobian vs finite differences: max error %.3g", cw);
    CHECK(cw < 1e-5, "COM Jacobian (%.3g)", cw);
}

static void test_com_support(void) {
    poise_body b;
    poise_body_init(&b, 1.75, NULL);
    poise_pose p;
    poise_fk fk;
    poise_pose_rest(&b, &p);
    poise_fk_compute(&b, &p, &fk);
    poise_vec3 com = poise_body_com(&b, &fk);
    poise_vec2 hull[8];
    int both[2] = {1, 1}, left[2] = {1, 0}, none[2] = {0, 0};
    int n = poise_support_polygon(&fk, both, hull);
    CHECK(n >= 4 && n <= 8, "support polygon of both feet has %d vertices", n);
    double d = poise_polygon_signed_distance(hull, n, (poise_vec2){com.x, com.z});
    check_note("neutral COM at (%.4f, %.4f, %.4f) m; %.1f mm inside the support polygon", com.x,
               com.y, com.z, -d * 1000);
    CHECK(d < -0.01, "neutral COM projects inside the support polygon (signed distance %.4f)", d);
    CHECK(com.y > 0.5 * 1.75 && com.y < 0.6 * 1.75, "COM height %.3f ~ 55%% of H", com.y);
    int nl = poise_support_polygon(&fk, left, hull);
    double dl = poise_polygon_signed_distance(hull, nl, (poise_vec2){com.x, com.z});
    CHECK(dl > 0, "neutral COM is outside the left foot alone (%.4f)", dl);
    CHECK(poise_support_polygon(&fk, none, hull) == 0, "no contact, no polygon");
    /* Hull of a square plus interior and collinear points. */
    poise_vec2 pts[] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}, {0.5, 0}, {0.2, 0.7}};
    poise_vec2 h[8];
    int hn = poise_convex_hull(pts, 7, h);
    CHECK(hn == 4, "square hull has 4 vertices, got %d", hn);
    double area = 0;
    for (int i = 0; i < hn; i++)
        area += h[i].x * h[(i + 1) % hn].y - h[(i + 1) % hn].x * h[i].y;
    CHECK(area > 0, "hull is counter-clockwise (area %.3f)", 0.5 * area);
    CHECK_NEAR(poise_polygon_signed_distance(h, hn, (poise_vec2){0.5, 0.4}), -0.4, 1e-12, "inside");
    CHECK_NEAR(poise_polygon_signed_distance(h, hn, (poise_vec2){2, 0.5}), 1.0, 1e-12, "outside");
}

static void test_rotations(void) {
    unsigned seed = 3;
    double worst = 0;
    for (int order = 0; order < 6; order++)
        for (int it = 0; it < 500; it++) {
            double a[3] = {(urand(&seed) * 2 - 1) * 3.1, (urand(&seed) * 2 - 1) * 1.5,
                           (urand(&seed) * 2 - 1) * 3.1};
            poise_quat q = poise_quat_from_euler(order, a);
            double b[3];
            poise_quat_to_euler(q, order, b);
            poise_quat r = poise_quat_from_euler(order, b);
            double e = poise_quat_angle_between(q, r);
            if (e > worst) worst = e;
            double nb[3];
            poise_quat_to_euler_near(q, order, a, nb);
            for (int k = 0; k < 3; k++)
                if (fabs(nb[k] - a[k]) > worst) worst = fabs(nb[k] - a[k]);
        }
    check_note("Euler round trip, 6 orders x 500: max error %.3g rad", worst);
    CHECK(worst < 1e-9, "Euler decompositions (%.3g)", worst);
    /* Joint rotations: 3-DOF round trip. */
    poise_body b;
    poise_body_init(&b, 1.7, NULL);
    poise_pose p;
    random_pose(&b, &p, &seed, 0.8);
    poise_pose p2 = p;
    for (int j = 1; j < POISE_JOINT_COUNT; j++) {
        poise_pose_set_joint_rotation(&p2, j, poise_pose_joint_rotation(&p, j));
    }
    double dw = 0;
    for (int i = 0; i < POISE_ANGLE_COUNT; i++)
        if (fabs(p2.angle[i] - p.angle[i]) > dw) dw = fabs(p2.angle[i] - p.angle[i]);
    CHECK(dw < 1e-9, "joint rotation set/get round trip (%.3g)", dw);
    double dofs[48];
    poise_pose_to_dofs(&p, dofs);
    poise_pose_from_dofs(&p2, dofs);
    CHECK(poise_quat_angle_between(p.root_rot, p2.root_rot) < 1e-12,
          "root rotation vector round trip");
    /* Sign conventions documented in body.h. */
    poise_fk fk, fk0;
    poise_pose rest;
    poise_pose_rest(&b, &rest);
    poise_fk_compute(&b, &rest, &fk0);
    poise_pose q = rest;
    q.angle[POISE_DOF_CHEST_X - 6] = 0.3;
    poise_fk_compute(&b, &q, &fk);
    CHECK(fk.end[POISE_END_HEAD].z > fk0.end[POISE_END_HEAD].z + 0.05, "+chest.x flexes forward");
    q = rest;
    q.angle[POISE_DOF_KNEE_L_X - 6] = 0.5;
    poise_fk_compute(&b, &q, &fk);
    CHECK(fk.joint[POISE_ANKLE_L].pos.z < fk0.joint[POISE_ANKLE_L].pos.z - 0.05,
          "+knee.x swings the shank back");
    q = rest;
    q.angle[POISE_DOF_ELBOW_R_X - 6] = -1.0;
    poise_fk_compute(&b, &q, &fk);
    CHECK(fk.joint[POISE_WRIST_R].pos.z > fk0.joint[POISE_WRIST_R].pos.z + 0.1,
          "-elbow.x brings the forearm forward");
}

int main(void) {
    test_layout();
    test_proportions();
    test_fk_invariants();
    test_jacobian();
    test_com_support();
    test_rotations();
    return check_done();
}
