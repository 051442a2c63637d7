/* Torso: spine DOFs = class weight x amplitude (+ abdomen offset), transverse twist
 * spread evenly, collars aligned/opposed, class names, checks. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "poise/torso.h"

static const int spine[4] = {POISE_ABDOMEN, POISE_CHEST, POISE_NECK, POISE_HEAD};

int main(void) {
    poise_error err;
    /* Every class pair, two amplitudes each. */
    double max_dev = 0;
    for (int sc = 0; sc < POISE_SPINE_CLASS_COUNT; sc++)
        for (int cc = 0; cc < POISE_SPINE_CLASS_COUNT; cc++) {
            poise_torso t = {
                sc,  cc, 0.7, -0.4, 0.32, 0.05, POISE_COLLAR_ALIGNED, POISE_COLLAR_OPPOSED,
                0.1, 0.2};
            poise_pose pose;
            memset(&pose, 0, sizeof pose);
            pose.angle[POISE_DOF_HIP_L_X - 6] = 0.123; /* must stay untouched */
            poise_torso_apply(&t, &pose);
            for (int j = 0; j < 4; j++) {
                double x = pose.angle[poise_joint_dof(spine[j], 0) - 6];
                double y = pose.angle[poise_joint_dof(spine[j], 1) - 6];
                double z = pose.angle[poise_joint_dof(spine[j], 2) - 6];
                double ex =
                    0.7 * poise_spine_weight(POISE_PLANE_SAGITTAL, sc, j) + (j == 0 ? 0.05 : 0);
                double ez = -0.4 * poise_spine_weight(POISE_PLANE_CORONAL, cc, j);
                max_dev = fmax(max_dev, fmax(fabs(x - ex), fmax(fabs(z - ez), fabs(y - 0.08))));
            }
            CHECK(pose.angle[POISE_DOF_HIP_L_X - 6] == 0.123, "legs untouched");
        }
    check_note("spine DOFs vs weight x amplitude over 25 class pairs: max deviation %.2e", max_dev);
    CHECK(max_dev < 1e-15, "spine DOFs = weight x amplitude (%g)", max_dev);

    /* The table as DESIGN.md reads it (spot values). */
    CHECK(poise_spine_weight(POISE_PLANE_SAGITTAL, POISE_SPINE_SMALL_C, 1) == .30,
          "small C chest X");
    CHECK(poise_spine_weight(POISE_PLANE_CORONAL, POISE_SPINE_LARGE_S, 0) == .08,
          "large S abdomen Z");
    CHECK(poise_spine_weight(POISE_PLANE_SAGITTAL, POISE_SPINE_STRAIGHT, 2) == 0, "straight");

    /* Large C positive flexes every spine joint forward (hunch). */
    poise_torso c = {POISE_SPINE_LARGE_C, POISE_SPINE_STRAIGHT, 0.5, 0, 0, 0, 0, 0, 0, 0};
    poise_pose pc;
    memset(&pc, 0, sizeof pc);
    poise_torso_apply(&c, &pc);
    for (int j = 0; j < 4; j++)
        CHECK(pc.angle[poise_joint_dof(spine[j], 0) - 6] > 0, "large C flexes joint %d", j);

    /* Collars: aligned Y + = both shoulders forward; opposed Z + = left up, right down. */
    poise_body body;
    poise_body_init(&body, 1.75, &err);
    poise_torso k = {0, 0, 0, 0, 0, 0, POISE_COLLAR_ALIGNED, POISE_COLLAR_OPPOSED, 0.2, 0.2};
    poise_pose rest, pk;
    poise_pose_rest(&body, &rest);
    pk = rest;
    poise_torso_apply(&k, &pk);
    poise_fk f0, f1;
    poise_fk_compute(&body, &rest, &f0);
    poise_fk_compute(&body, &pk, &f1);
    double dzl = f1.joint[POISE_SHOULDER_L].pos.z - f0.joint[POISE_SHOULDER_L].pos.z;
    double dzr = f1.joint[POISE_SHOULDER_R].pos.z - f0.joint[POISE_SHOULDER_R].pos.z;
    double dyl = f1.joint[POISE_SHOULDER_L].pos.y - f0.joint[POISE_SHOULDER_L].pos.y;
    double dyr = f1.joint[POISE_SHOULDER_R].pos.y - f0.joint[POISE_SHOULDER_R].pos.y;
    check_note("aligned Y 0.2: shoulders forward by %.4f / %.4f m; opposed Z 0.2: up %.4f / %.4f m",
               dzl, dzr, dyl, dyr);
    CHECK(dzl > 0.005 && dzr > 0.005, "aligned Y moves both shoulders forward");
    CHECK(dyl > 0.005 && dyr < -0.005, "opposed Z: left up, right down");
    k.collar_y_state = POISE_COLLAR_OPPOSED, k.collar_z_state = POISE_COLLAR_ALIGNED;
    pk = rest;
    poise_torso_apply(&k, &pk);
    poise_fk_compute(&body, &pk, &f1);
    dzl = f1.joint[POISE_SHOULDER_L].pos.z - f0.joint[POISE_SHOULDER_L].pos.z;
    dzr = f1.joint[POISE_SHOULDER_R].pos.z - f0.joint[POISE_SHOULDER_R].pos.z;
    dyl = f1.joint[POISE_SHOULDER_L].pos.y - f0.joint[POISE_SHOULDER_L].pos.y;
    dyr = f1.joint[POISE_SHOULDER_R].pos.y - f0.joint[POISE_SHOULDER_R].pos.y;
    CHECK(dzl < -0.005 && dzr > 0.005, "opposed Y turns like a +twist: left back, right forward");
    CHECK(dyl > 0.005 && dyr > 0.005, "aligned Z is a shrug");

    /* Names. */
    CHECK(poise_spine_class_from_name("Large S") == POISE_SPINE_LARGE_S, "Large S");
    CHECK(poise_spine_class_from_name("small_c") == POISE_SPINE_SMALL_C, "small_c");
    CHECK(poise_spine_class_from_name("medium-s") == -1, "unknown class");
    CHECK(poise_collar_state_from_name("opposed") == POISE_COLLAR_OPPOSED, "opposed");
    CHECK(poise_collar_state_from_name("crossed") == -1, "unknown state");

    /* Checks. */
    poise_torso bad = c;
    bad.sagittal = NAN;
    CHECK(poise_torso_check(&bad, &err) != 0, "NaN amplitude rejected");
    check_note("NaN amplitude: %s", err.message);
    bad = c;
    bad.coronal_class = (poise_spine_class)9;
    CHECK(poise_torso_check(&bad, &err) != 0, "unknown class rejected");
    CHECK(poise_torso_check(&c, &err) == 0, "valid torso accepted");
    return check_done();
}
