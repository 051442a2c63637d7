/* The camera model and rig files (capture/poise/camera.h, rig.h):
 * 1. our projection agrees with cv::projectPoints within 1e-6 px over many random
 *    cameras (distortion included) and points;
 * 2. the projection Jacobian matches central finite differences;
 * 3. undistortion inverts distortion;
 * 4. look_at gives a level camera whose optical axis hits the target;
 * 5. rig files round-trip exactly, and bad rig files fail with file:line:column and
 *    what was expected. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/camera.h"
#include "poise/project_cv.h"
#include "poise/rig.h"

static uint64_t rng_state = 0x12345678abcdefull;
static double urand(double lo, double hi) {
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (hi - lo) * ((rng_state >> 11) * (1.0 / 9007199254740992.0));
}

static poise_quat random_rotation(void) {
    poise_quat q = {urand(-1, 1), urand(-1, 1), urand(-1, 1), urand(-1, 1)};
    return poise_quat_normalize(q);
}

static void random_camera(poise_camera *cam) {
    poise_camera_init(cam, "rand", 1280, 720, urand(0.6, 1.6));
    cam->fy = cam->fx * urand(0.98, 1.02);
    cam->cx += urand(-20, 20), cam->cy += urand(-20, 20);
    cam->dist[0] = urand(-0.4, 0.4), cam->dist[1] = urand(-0.2, 0.2);
    cam->dist[2] = urand(-0.01, 0.01), cam->dist[3] = urand(-0.01, 0.01);
    cam->dist[4] = urand(-0.1, 0.1);
    cam->R = poise_quat_to_mat3(random_rotation());
    cam->t = poise_v3(urand(-3, 3), urand(-3, 3), urand(-3, 3));
}

/* A world point that lands in front of the camera within the normalised box |x|,|y| < 0.7. */
static poise_vec3 random_point(const poise_camera *cam) {
    poise_vec3 pc = {urand(-0.7, 0.7), urand(-0.7, 0.7), 1};
    pc = poise_v3_scale(pc, urand(0.3, 20));
    /* world = R^T (pc - t) */
    return poise_mat3_apply(poise_mat3_transpose(cam->R), poise_v3_sub(pc, cam->t));
}

static void check_projection_vs_opencv(void) {
    enum { NCAM = 400, NPT = 100 };
    double worst = 0;
    int failures = 0;
    for (int c = 0; c < NCAM; c++) {
        poise_camera cam;
        random_camera(&cam);
        poise_vec3 pts[NPT];
        double ours[2 * NPT], ref[2 * NPT];
        for (int i = 0; i < NPT; i++) {
            pts[i] = random_point(&cam);
            if (poise_camera_project(&cam, pts[i], &ours[2 * i], NULL)) failures++;
        }
        poise_error err;
        int rc = poise_cv_project_points(&cam, pts, NPT, ref, &err);
        CHECK(rc == 0, "cv::projectPoints: %s", err.message);
        for (int i = 0; i < 2 * NPT; i++)
            if (fabs(ours[i] - ref[i]) > worst) worst = fabs(ours[i] - ref[i]);
    }
    check_note("projection vs cv::projectPoints: %d cameras x %d points (k1 +-0.4, k2 +-0.2, "
               "p +-0.01, k3 +-0.1): max |difference| %.3g px",
               NCAM, NPT, worst);
    CHECK(failures == 0, "%d points in front reported behind", failures);
    CHECK_NEAR(worst, 0, 1e-6, "max projection difference vs OpenCV (px)");

    /* Behind the camera: flagged. */
    poise_camera cam;
    poise_camera_init(&cam, "c", 640, 480, 1.0);
    double px[2];
    CHECK(poise_camera_project(&cam, poise_v3(0, 0, -1), px, NULL) != 0,
          "a point behind the camera must be flagged");
    CHECK(poise_camera_project(&cam, poise_v3(0, 0, 2), px, NULL) == 0, "point in front");
    CHECK_NEAR(px[0], 319.5, 1e-12, "principal point x = (w-1)/2 (pixel-centre convention)");
    CHECK_NEAR(px[1], 239.5, 1e-12, "principal point y");
}

static void check_jacobian(void) {
    double worst = 0;
    for (int c = 0; c < 50; c++) {
        poise_camera cam;
        random_camera(&cam);
        for (int i = 0; i < 20; i++) {
            poise_vec3 p = random_point(&cam);
            double J[6], px[2];
            poise_camera_project(&cam, p, px, J);
            const double h = 1e-6;
            for (int a = 0; a < 3; a++) {
                poise_vec3 pp = p, pm = p;
                if (a == 0) pp.x += h, pm.x -= h;
                if (a == 1) pp.y += h, pm.y -= h;
                if (a == 2) pp.z += h, pm.z -= h;
                double up[2], um[2];
                poise_camera_project(&cam, pp, up, NULL);
                poise_camera_project(&cam, pm, um, NULL);
                for (int r = 0; r < 2; r++) {
                    double fd = (up[r] - um[r]) / (2 * h);
                    double e = fabs(fd - J[3 * r + a]) / (1 + fabs(fd));
                    if (e > worst) worst = e;
                }
            }
        }
    }
    check_note("projection Jacobian vs central differences: max relative error %.3g", worst);
    CHECK(worst < 1e-5, "Jacobian relative error %.3g", worst);
}

/* True when the radial distortion r -> r (1 + k1 r^2 + k2 r^4 + k3 r^6) is increasing on
 * [0, r]: inside that radius the lens model is one-to-one (a real lens's valid field);
 * beyond it the inverse is not unique. */
static int radial_monotonic(const poise_camera *cam, double r) {
    for (double s = 0; s <= r; s += r / 64) {
        double s2 = s * s;
        double d = 1 + 3 * cam->dist[0] * s2 + 5 * cam->dist[1] * s2 * s2 +
                   7 * cam->dist[4] * s2 * s2 * s2;
        if (d <= 0.2) return 0;
    }
    return 1;
}

static void check_undistort(void) {
    double worst = 0;
    int nfail = 0, ntested = 0;
    for (int c = 0; c < 200; c++) {
        poise_camera cam;
        random_camera(&cam);
        for (int i = 0; i < 50; i++) {
            poise_vec2 xn = {urand(-0.6, 0.6), urand(-0.6, 0.6)}, back;
            if (!radial_monotonic(&cam, 1.2 * hypot(xn.x, xn.y))) continue;
            ntested++;
            poise_vec2 xd = poise_camera_distort(&cam, xn, NULL);
            if (poise_camera_undistort(&cam, xd, &back)) nfail++;
            double e = hypot(back.x - xn.x, back.y - xn.y) * cam.fx;
            if (e > worst) worst = e;
        }
    }
    check_note("undistort(distort(x)): %d points inside the lens's one-to-one field: max error "
               "%.3g px, %d non-converged",
               ntested, worst, nfail);
    CHECK(ntested > 5000, "only %d points tested", ntested);
    CHECK(nfail == 0, "%d undistortions did not converge", nfail);
    CHECK_NEAR(worst, 0, 1e-8, "undistortion round trip (px)");
}

static void check_look_at(void) {
    poise_camera cam;
    poise_camera_init(&cam, "c", 1280, 720, 1.0);
    poise_vec3 eye = {3, 1.5, 4}, target = {0, 1, 0};
    poise_camera_look_at(&cam, eye, target, poise_v3(0, 1, 0));
    poise_error err;
    CHECK(poise_camera_validate(&cam, &err) == 0, "look_at camera invalid: %s", err.message);
    double px[2];
    poise_camera_project(&cam, target, px, NULL);
    CHECK_NEAR(px[0], cam.cx, 1e-9, "target projects to the principal point (x)");
    CHECK_NEAR(px[1], cam.cy, 1e-9, "target projects to the principal point (y)");
    poise_vec3 c = poise_camera_centre(&cam);
    CHECK_NEAR(poise_v3_dist(c, eye), 0, 1e-12, "camera centre is the eye");
    /* Level: image x axis (row 0 of R) has no world-Y component; a point above the
     * target is higher in the image (smaller v). */
    CHECK_NEAR(cam.R.m[1], 0, 1e-12, "camera x axis is horizontal");
    double up[2];
    poise_camera_project(&cam, poise_v3(0, 1.5, 0), up, NULL);
    CHECK(up[1] < px[1], "world up is image up (v %.1f vs %.1f)", up[1], px[1]);
    /* The character's left (+X) seen from the front (camera at +Z looking at -Z) is on
     * the image right. */
    poise_camera_look_at(&cam, poise_v3(0, 1, 5), target, poise_v3(0, 1, 0));
    double left[2];
    poise_camera_project(&cam, poise_v3(0.5, 1, 0), left, NULL);
    CHECK(left[0] > cam.cx, "+X appears on the right when seen from the front");
}

static const char *good_rig =
    "{\"cameras\": [\n"
    "  {\"name\": \"cam0\", \"width\": 1280, \"height\": 720, \"fx\": 900, \"fy\": 901,\n"
    "   \"cx\": 639.5, \"cy\": 359.5, \"dist\": [-0.1, 0.02, 0.001, -0.001, 0],\n"
    "   \"R\": [1, 0, 0, 0, 1, 0, 0, 0, 1], \"t\": [0, -1, 4]}\n"
    "]}\n";

/* Parses text expected to fail; checks "rig.json:<line>:<col>:" and a phrase. */
static void expect_bad(const char *text, int line, const char *phrase) {
    poise_rig rig;
    poise_error err;
    int rc = poise_rig_parse(text, "rig.json", &rig, &err);
    CHECK(rc != 0, "bad rig accepted (expected '%s')", phrase);
    if (rc == 0) {
        poise_rig_free(&rig);
        return;
    }
    char want[64];
    snprintf(want, sizeof want, "rig.json:%d:", line);
    CHECK(strncmp(err.message, want, strlen(want)) == 0, "message '%s' should start with '%s'",
          err.message, want);
    CHECK(strstr(err.message, phrase) != NULL, "message '%s' should mention '%s'", err.message,
          phrase);
    check_note("bad rig -> %s", err.message);
}

static char *replace(const char *s, const char *from, const char *to) {
    const char *p = strstr(s, from);
    if (!p) return NULL;
    size_t n = strlen(s) - strlen(from) + strlen(to) + 1;
    char *out = malloc(n);
    snprintf(out, n, "%.*s%s%s", (int)(p - s), s, to, p + strlen(from));
    return out;
}

static void check_rig_files(void) {
    const char *tmp = check_env("POISE_TMP");
    const char *path = check_path(tmp, "test_camera_rig.json");
    poise_rig rig, back;
    poise_error err;
    CHECK(poise_rig_alloc(&rig, 3, &err) == 0, "alloc");
    for (int i = 0; i < 3; i++) {
        random_camera(&rig.cameras[i]);
        snprintf(rig.cameras[i].name, sizeof rig.cameras[i].name, "cam%d", i);
    }
    CHECK(poise_rig_save(path, &rig, &err) == 0, "save: %s", err.message);
    int rc = poise_rig_load(path, &back, &err);
    CHECK(rc == 0, "load: %s", err.message);
    if (rc == 0) {
        CHECK(back.ncameras == 3, "cameras %d", back.ncameras);
        int same =
            back.ncameras == 3 && !memcmp(back.cameras, rig.cameras, 3 * sizeof *rig.cameras);
        CHECK(same, "rig round trip must be bit-exact");
        poise_rig_free(&back);
    }
    poise_rig_free(&rig);

    CHECK(poise_rig_parse(good_rig, "rig.json", &rig, &err) == 0, "good rig: %s", err.message);
    if (rig.ncameras == 1) {
        CHECK_NEAR(rig.cameras[0].fy, 901, 0, "fy read");
        CHECK_NEAR(rig.cameras[0].dist[0], -0.1, 0, "k1 read");
        CHECK_NEAR(rig.cameras[0].t.z, 4, 0, "t read");
    }
    poise_rig_free(&rig);

    struct {
        const char *from, *to;
        int line;
        const char *phrase;
    } cases[] = {
        {"\"fy\": 901", "\"fyy\": 901", 2, "unknown key 'fyy'"},
        {"\"width\": 1280", "\"width\": \"1280\"", 2, "width"},
        {"\"fx\": 900", "\"fx\": -900", 2, "fx"},
        {"[1, 0, 0, 0, 1, 0, 0, 0, 1]", "[1, 0, 0, 0, 2, 0, 0, 0, 1]", 4, "not a rotation"},
        {"[1, 0, 0, 0, 1, 0, 0, 0, 1]", "[1, 0, 0, 0, 1, 0, 0, 0, -1]", 4, "not a rotation"},
        {"\"t\": [0, -1, 4]", "\"t\": [0, -1]", 4, "t"},
        {"\"cy\": 359.5, ", "", 2, "missing key 'cy'"},
        {"0.001, -0.001, 0]", "0.001 -0.001, 0]", 3, ""},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char *bad = replace(good_rig, cases[i].from, cases[i].to);
        CHECK(bad != NULL, "test case %zu: pattern not found", i);
        if (!bad) continue;
        expect_bad(bad, cases[i].line, cases[i].phrase);
        free(bad);
    }
    expect_bad("{\"cameras\": []}", 1, "empty");
    expect_bad("{\"camera\": []}", 1, "unknown key 'camera'");
    expect_bad("{\"cameras\": [\n 3\n]}", 2, "must be an object");
    char two[2048];
    const char *cam = strstr(good_rig, "  {");
    snprintf(two, sizeof two, "{\"cameras\": [\n%.*s,\n%.*s]}", (int)(strstr(cam, "}") - cam + 1),
             cam, (int)(strstr(cam, "}") - cam + 1), cam);
    expect_bad(two, 5, "duplicate camera name 'cam0'");
    rc = poise_rig_load(check_path(tmp, "no-such-rig.json"), &rig, &err);
    CHECK(rc != 0 && strstr(err.message, "no-such-rig.json"), "missing file: %s", err.message);
}

int main(void) {
    check_projection_vs_opencv();
    check_jacobian();
    check_undistort();
    check_look_at();
    check_rig_files();
    return check_done();
}
