/* Scene files and motions:
 * - bad scene files (unknown keys, wrong types, missing motion, impossible cameras)
 *   fail with "<file>:<line>:<col>: ..." pointing at the offending key or value;
 * - the shipped scenes load and their bodies differ from the default proportions;
 * - built-in motions keep planted feet still (heel drift), respect joint limits,
 *   keep the COM over the support polygon, and move smoothly (no frame-to-frame
 *   jumps above 8 deg per joint at 60 Hz, i.e. 480 deg/s, faster than a swing knee). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "scene.h"

static const char *good_camera =
    "{\"width\": 640, \"height\": 480, \"fx\": 500, \"position\": [0, 1.4, 3]}";

/* Parses `text`, expects failure at line:col with `fragment` in the message. */
static void expect_error(const char *what, const char *text, int line, int col,
                         const char *fragment) {
    poise_scene s;
    poise_error err;
    int rc = poise_scene_parse(text, strlen(text), "bad.json", &s, &err);
    CHECK(rc != 0, "%s: parsed", what);
    if (rc == 0) {
        poise_scene_free(&s);
        return;
    }
    char want[64];
    snprintf(want, sizeof want, "bad.json:%d:%d: ", line, col);
    CHECK(strncmp(err.message, want, strlen(want)) == 0, "%s: '%s' does not start with '%s'", what,
          err.message, want);
    CHECK(strstr(err.message, fragment) != NULL, "%s: '%s' lacks '%s'", what, err.message,
          fragment);
    check_note("%s -> %s", what, err.message);
}

static void check_errors(void) {
    char buf[2048];
    snprintf(buf, sizeof buf,
             "{\"motion\": [{\"type\": \"idle\"}],\n \"cameras\": [%s],\n"
             " \"fsp\": 30}",
             good_camera);
    expect_error("unknown key", buf, 3, 2, "unknown key 'fsp'");
    snprintf(buf, sizeof buf,
             "{\"motion\": [{\"type\": \"idle\", \"duration\": \"long\"}],\n \"cameras\": [%s]}",
             good_camera);
    expect_error("wrong type", buf, 1, 42, "'duration' must be a number");
    snprintf(buf, sizeof buf, "{\n  \"cameras\": [%s]\n}", good_camera);
    expect_error("missing motion", buf, 1, 1, "missing key 'motion'");
    expect_error("camera behind",
                 "{\"motion\": {\"type\": \"crouch\"},\n \"cameras\": [\n   {\"width\": 640, "
                 "\"height\": 480, \"fx\": 500,\n    \"position\": [0, 1, 3], \"look_at\": [0, 1, "
                 "6]}]}",
                 3, 4, "not in its view");
    expect_error("camera at its target",
                 "{\"motion\": {\"type\": \"crouch\"}, \"cameras\": [{\"width\": 640, \"height\": "
                 "480,\n \"fx\": 500, \"position\": [0, 1, 3], \"look_at\": [0, 1, 3]}]}",
                 2, 47, "look_at equals position");
    expect_error("negative focal length",
                 "{\"motion\": {\"type\": \"idle\"}, \"cameras\": [{\"width\": 640, \"height\": "
                 "480, \"fx\": -5, \"position\": [0, 1, 3]}]}",
                 1, 78, "'fx' = -5 is out of range");
    expect_error("unknown motion type", "{\"motion\": [{\"type\": \"dance\"}], \"cameras\": []}", 1,
                 22, "unknown motion type 'dance'");
    expect_error("unknown bone",
                 "{\"body\": {\"scale\": {\"femur\": 1.1}}, \"motion\": [{\"type\": \"idle\"}]}", 1,
                 21, "unknown bone 'femur'");
    expect_error("syntax", "{\"motion\": [,]}", 1, 13, "");
}

static void check_shipped(const char *src) {
    const char *names[] = {"studio4", "mono", "hard"};
    poise_body def;
    for (int i = 0; i < 3; i++) {
        char p[1024];
        snprintf(p, sizeof p, "%s/data-synthetic/scenes/%s.json", src, names[i]);
        poise_scene s;
        poise_error err;
        int rc = poise_scene_load(p, &s, &err);
        CHECK(rc == 0, "%s: %s", names[i], err.message);
        if (rc) continue;
        poise_body_init(&def, s.body.height, NULL);
        double most = 0;
        for (int b = 0; b < POISE_BONE_COUNT; b++) {
            double r = poise_body_length(&s.body, b) / poise_body_length(&def, b);
            if (fabs(r - 1) > most) most = fabs(r - 1);
        }
        check_note("%s: height %.2f m, %d cameras, %d frames, largest bone change %.1f%%", names[i],
                   s.body.height, s.rig.ncameras, poise_scene_frame_count(&s), 100 * most);
        CHECK(fabs(s.body.height - 1.75) > 0.02, "%s: default height", names[i]);
        CHECK(most > 0.02, "%s: bones are the default proportions", names[i]);
        poise_scene_free(&s);
    }
}

/* Runs one motion segment at 60 Hz and measures what plausibility needs. */
static void check_motion(int kind) {
    poise_body b;
    poise_body_init(&b, 1.68, NULL);
    poise_body_set_length(&b, POISE_BONE_THIGH_L, 0.41, NULL);
    poise_motion_segment seg;
    poise_motion_segment_default(&seg, kind);
    poise_motion m = {1, &seg, NULL, 0, 0};
    double T = poise_motion_duration(&m), dt = 1.0 / 60;
    poise_pose prev;
    poise_vec3 heel0[2];
    double drift = 0, limit = 0, jump = 0, com_out = -1;
    int limit_dof = 0;
    int planted_frames = 0;
    for (int f = 0; f * dt <= T + 1e-9; f++) {
        poise_pose p;
        poise_motion_sample(&m, &b, f * dt, &p, NULL);
        poise_fk fk;
        poise_fk_compute(&b, &p, &fk);
        for (int d = 6; d < POISE_DOF_COUNT; d++) {
            double lo, hi, v = p.angle[d - 6];
            poise_dof_limits(d, &lo, &hi);
            double e = v < lo ? lo - v : v > hi ? v - hi : 0;
            if (e > limit) limit = e, limit_dof = d;
            if (f > 0 && fabs(v - prev.angle[d - 6]) > jump) jump = fabs(v - prev.angle[d - 6]);
        }
        int both = fk.monitor[0][POISE_MON_HEEL].y < 1e-6 && fk.monitor[1][POISE_MON_HEEL].y < 1e-6;
        if (f == 0) heel0[0] = fk.monitor[0][0], heel0[1] = fk.monitor[1][0];
        if (kind != POISE_MOTION_STEP && kind != POISE_MOTION_TURN && kind != POISE_MOTION_ROM) {
            for (int s = 0; s < 2; s++)
                drift = fmax(drift, poise_v3_dist(fk.monitor[s][0], heel0[s]));
            planted_frames++;
        }
        if (both) {
            int contact[2] = {1, 1};
            poise_vec2 hull[8];
            int n = poise_support_polygon(&fk, contact, hull);
            poise_vec3 com = poise_body_com(&b, &fk);
            double sd = poise_polygon_signed_distance(hull, n, (poise_vec2){com.x, com.z});
            if (sd > com_out) com_out = sd;
        }
        prev = p;
    }
    check_note("motion %s: %.1f s, heel drift %.2e m, limit excess %.2f deg, largest step "
               "%.2f deg/frame at 60 Hz, COM-to-support distance max %+.3f m (negative: inside)",
               poise_motion_kind_name(kind), T, drift, limit / POISE_DEG, jump / POISE_DEG,
               com_out);
    if (planted_frames)
        CHECK(drift < 1e-6, "%s: planted heels move %.3g m", poise_motion_kind_name(kind), drift);
    CHECK(limit < 0.5 * POISE_DEG, "%s: joint limit of %s exceeded by %.2f deg",
          poise_motion_kind_name(kind), poise_dof_name(limit_dof), limit / POISE_DEG);
    CHECK(jump < 8 * POISE_DEG, "%s: %.2f deg jump between frames", poise_motion_kind_name(kind),
          jump / POISE_DEG);
    CHECK(com_out < 0, "%s: COM leaves the support polygon by %.3f m with both feet down",
          poise_motion_kind_name(kind), com_out);
}

int main(void) {
    const char *src = check_env("POISE_SOURCE_DIR");
    check_errors();
    check_shipped(src);
    for (int k = 0; k < POISE_MOTION_KIND_COUNT; k++)
        check_motion(k);
    return check_done();
}
