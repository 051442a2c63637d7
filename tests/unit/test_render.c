/* The renderer's behaviour (data-synthetic/render.h), with numbers:
 * 1. capsule meshes are closed and wound counter-clockwise about outward normals (the
 *    back-face culling relies on it);
 * 2. occlusion is real: a world-fixed tag behind the torso, facing the camera, is found
 *    by the AprilTag detector and has visible ~1 without the body, and with the body in
 *    between it is absent from the detector's output and has visible 0;
 *    a tag facing away has visible 0; a tag half outside the image has visible ~0.5;
 * 3. determinism: the same inputs and seed give identical bytes (fresh renderer or
 *    reused, with noise, lens and motion blur); another seed changes the noise;
 * 4. motion blur averages the sub-frames; the noise has the requested sigma. */
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "render.h"
#include "render_internal.h"

static void check_meshes(void) {
    poise_body body;
    poise_error err;
    poise_body_init(&body, 1.8, &err);
    poise_capsule caps[POISE_CAPSULE_MAX];
    int n = poise_body_capsules(&body, caps);
    CHECK(n >= 16, "only %d capsules", n);
    int bad = 0, total = 0;
    double worst_vol = 0;
    for (int i = 0; i < n; i++) {
        capsule_mesh m;
        CHECK(capsule_mesh_build(&caps[i], 24, &m) == 0, "mesh %d", i);
        double vol = 0; /* divergence theorem: closed and outward -> volume of the capsule */
        for (int t = 0; t < m.ntris; t++) {
            poise_vec3 a = m.pos[m.tri[t][0]], b = m.pos[m.tri[t][1]], c = m.pos[m.tri[t][2]];
            poise_vec3 nrm = poise_v3_cross(poise_v3_sub(b, a), poise_v3_sub(c, a));
            poise_vec3 mid = poise_v3_scale(poise_v3_add(poise_v3_add(a, b), c), 1.0 / 3);
            poise_vec3 outward = poise_v3_add(
                poise_v3_add(m.normal[m.tri[t][0]], m.normal[m.tri[t][1]]), m.normal[m.tri[t][2]]);
            bad += poise_v3_dot(nrm, outward) <= 0;
            total++;
            vol += poise_v3_dot(mid, nrm) / 6.0;
        }
        double r = caps[i].radius, len = poise_v3_dist(caps[i].a, caps[i].b);
        double want = POISE_PI * r * r * len + 4.0 / 3 * POISE_PI * r * r * r;
        double rel = fabs(vol - want) / want;
        if (rel > worst_vol) worst_vol = rel;
        capsule_mesh_free(&m);
    }
    check_note("%d capsules, %d triangles: %d wound inwards; mesh volume vs capsule volume: max "
               "relative deficit %.3f",
               n, total, bad, worst_vol);
    CHECK(bad == 0, "%d triangles wound inwards", bad);
    CHECK(worst_vol < 0.05, "mesh volume off by %.3f", worst_vol);
}

typedef struct scene {
    poise_body body;
    poise_pose pose;
    poise_camera cam;
    poise_renderer *r;
} scene;

static int count_detections(apriltag_detector_t *td, uint8_t *px, int w, int h, int id) {
    image_u8_t im = {.width = w, .height = h, .stride = w, .buf = px};
    zarray_t *dets = apriltag_detector_detect(td, &im);
    int n = 0;
    for (int i = 0; i < zarray_size(dets); i++) {
        apriltag_detection_t *det;
        zarray_get(dets, i, &det);
        n += det->id == id;
    }
    apriltag_detections_destroy(dets);
    return n;
}

static void check_occlusion(void) {
    poise_error err;
    poise_body body;
    poise_body_init(&body, 1.75, &err);
    poise_pose pose;
    poise_pose_rest(&body, &pose);
    poise_render_options opt;
    poise_render_options_default(&opt);
    poise_renderer *r = NULL;
    CHECK(poise_renderer_create(&opt, &r, &err) == 0, "create: %s", err.message);
    if (!r) return;
    const int W = 960, H = 720;
    poise_camera cam;
    poise_camera_init(&cam, "front", W, H, 55 * POISE_DEG);
    cam.dist[0] = -0.08;
    poise_camera_look_at(&cam, poise_v3(0, 1.3, 2.5), poise_v3(0, 1.3, 0), poise_v3(0, 1, 0));
    /* Tag 0: world-fixed 40 cm behind the chest, facing the camera (+Z): printed face
     * looks along -z of the tag frame, so tag z = world -Z: rotate 180 deg about Y. */
    poise_render_tag tags[3];
    memset(tags, 0, sizeof tags);
    tags[0].id = 5, tags[0].joint = -1, tags[0].size = 0.12, tags[0].backing = 0.02;
    tags[0].pose.rot = poise_quat_about(1, POISE_PI);
    tags[0].pose.pos = poise_v3(0, 1.3, -0.4);
    /* Tag 1: same place but facing away from the camera. */
    tags[1] = tags[0];
    tags[1].id = 6, tags[1].pose.rot = poise_quat_identity();
    tags[1].pose.pos = poise_v3(0.8, 1.3, -0.4);
    /* Tag 2: half outside the image's left edge (at the image plane depth). */
    tags[2] = tags[0];
    tags[2].id = 7;
    double px[2];
    {
        /* find the world x whose projection is the left image edge at z = -0.4 */
        double lo = -5, hi = 0;
        for (int it = 0; it < 60; it++) {
            double mid = 0.5 * (lo + hi);
            poise_camera_project(&cam, poise_v3(mid, 1.3, -0.4), px, NULL);
            if (px[0] < -0.5)
                lo = mid;
            else
                hi = mid;
        }
        tags[2].pose.pos = poise_v3(lo, 1.3, -0.4);
    }
    uint8_t *img = malloc((size_t)W * H);
    double vis[3];
    apriltag_family_t *family = tag36h11_create();
    apriltag_detector_t *td = apriltag_detector_create();
    apriltag_detector_add_family(td, family);
    td->quad_decimate = 1, td->refine_edges = 1, td->nthreads = 1;

    poise_render_subframe empty = {NULL, NULL, tags, 3, NULL, 0};
    CHECK(poise_render_frame(r, &cam, &empty, 1, 1, img, vis, &err) == 0, "%s", err.message);
    int found_alone = count_detections(td, img, W, H, 5);
    check_note("without the body: tag 5 detected %d time(s), visible %.3f; tag facing away "
               "visible %.3f; tag half outside the image visible %.3f",
               found_alone, vis[0], vis[1], vis[2]);
    CHECK(found_alone == 1, "tag 5 not detected without the body");
    CHECK_NEAR(vis[0], 1.0, 0.02, "visible of an unoccluded tag");
    CHECK_NEAR(vis[1], 0.0, 0.0, "visible of a tag facing away");
    CHECK_NEAR(vis[2], 0.5, 0.03, "visible of a tag half outside the image");

    poise_render_subframe with = {&body, &pose, tags, 1, NULL, 0};
    CHECK(poise_render_frame(r, &cam, &with, 1, 1, img, vis, &err) == 0, "%s", err.message);
    int found_behind = count_detections(td, img, W, H, 5);
    check_note("behind the torso: tag 5 detected %d time(s), visible %.3f", found_behind, vis[0]);
    CHECK(found_behind == 0, "tag behind the torso was detected");
    CHECK_NEAR(vis[0], 0.0, 0.0, "visible of a tag behind the torso");

    /* Partial occlusion: move the tag sideways so the torso's edge cuts it. */
    poise_render_tag part = tags[0];
    double best = -1;
    for (double x = 0.05; x < 0.5; x += 0.01) {
        part.pose.pos.x = x;
        poise_render_subframe sf = {&body, &pose, &part, 1, NULL, 0};
        poise_render_frame(r, &cam, &sf, 1, 1, img, vis, &err);
        if (vis[0] > 0.3 && vis[0] < 0.7) {
            best = vis[0];
            break;
        }
    }
    check_note("a tag partly behind the torso's edge: visible %.3f", best);
    CHECK(best > 0.3 && best < 0.7, "no partial visibility found (%.3f)", best);

    apriltag_detector_destroy(td);
    tag36h11_destroy(family);
    free(img);
    poise_renderer_destroy(r);
}

static uint64_t fnv(const uint8_t *p, size_t n) {
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; i++)
        h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

/* Renders a blurred, noisy, distorted frame; returns its hash. */
static uint64_t render_once(poise_renderer *r, uint64_t seed, uint8_t *img) {
    poise_error err;
    poise_body body;
    poise_body_init(&body, 1.7, &err);
    poise_pose poses[3];
    poise_render_subframe subs[3];
    poise_capsule caps[POISE_CAPSULE_MAX];
    poise_body_capsules(&body, caps);
    poise_render_tag tag = {11, caps[2].joint,
                            poise_capsule_surface_pose(&caps[2], 0.5, 0, 0, 0.002), 0.1, 0.015};
    for (int s = 0; s < 3; s++) {
        poise_pose_rest(&body, &poses[s]);
        poses[s].angle[POISE_DOF_SHOULDER_L_Z - 6] = 0.3 + 0.1 * s;
        poses[s].root_pos.x += 0.02 * s;
        subs[s] = (poise_render_subframe){&body, &poses[s], &tag, 1, NULL, 0};
    }
    poise_camera cam;
    poise_camera_init(&cam, "c", 640, 480, 1.0);
    cam.dist[0] = -0.1, cam.dist[2] = 0.001;
    poise_camera_look_at(&cam, poise_v3(1, 1.2, 3), poise_v3(0, 1, 0), poise_v3(0, 1, 0));
    double vis;
    if (poise_render_frame(r, &cam, subs, 3, seed, img, &vis, &err)) {
        CHECK(0, "render: %s", err.message);
        return 0;
    }
    return fnv(img, 640 * 480);
}

static void check_determinism(void) {
    poise_render_options opt;
    poise_render_options_default(&opt);
    opt.noise_sigma = 4;
    poise_error err;
    poise_renderer *a = NULL, *b = NULL;
    poise_renderer_create(&opt, &a, &err);
    poise_renderer_create(&opt, &b, &err);
    uint8_t *i1 = malloc(640 * 480), *i2 = malloc(640 * 480), *i3 = malloc(640 * 480);
    uint64_t h1 = render_once(a, 42, i1);
    uint64_t h2 = render_once(a, 42, i2); /* reused renderer, warm caches */
    uint64_t h3 = render_once(b, 42, i3); /* fresh renderer */
    CHECK(memcmp(i1, i2, 640 * 480) == 0, "reused renderer gave different bytes");
    CHECK(memcmp(i1, i3, 640 * 480) == 0, "fresh renderer gave different bytes");
    uint64_t h4 = render_once(a, 43, i2);
    long differ = 0;
    double sum = 0, sum2 = 0;
    for (int i = 0; i < 640 * 480; i++) {
        differ += i1[i] != i2[i];
        double d = (double)i1[i] - i2[i];
        sum += d, sum2 += d * d;
    }
    /* Two independent noise draws: difference sigma = sqrt(2) * 4 (less where clipped). */
    double sd = sqrt(sum2 / (640 * 480) - pow(sum / (640 * 480), 2));
    check_note("determinism: hashes %016llx %016llx %016llx (same seed), %016llx (seed 43); "
               "%ld pixels differ, difference sigma %.2f (expected ~%.2f)",
               (unsigned long long)h1, (unsigned long long)h2, (unsigned long long)h3,
               (unsigned long long)h4, differ, sd, 4 * sqrt(2.0));
    CHECK(h4 != h1 && differ > 640 * 480 / 2, "another seed must change the noise");
    CHECK_NEAR(sd, 4 * sqrt(2.0), 0.4, "noise sigma (difference of two seeds / sqrt 2)");
    free(i1), free(i2), free(i3);
    poise_renderer_destroy(a);
    poise_renderer_destroy(b);
}

/* Motion blur: a bright tag moving across two positions leaves a half-intensity mix. */
static void check_blur(void) {
    poise_render_options opt;
    poise_render_options_default(&opt);
    opt.floor = 0;
    poise_error err;
    poise_renderer *r = NULL;
    poise_renderer_create(&opt, &r, &err);
    poise_camera cam;
    poise_camera_init(&cam, "c", 320, 240, 1.0);
    poise_camera_look_at(&cam, poise_v3(0, 1, 3), poise_v3(0, 1, 0), poise_v3(0, 1, 0));
    poise_render_tag t[2];
    memset(t, 0, sizeof t);
    for (int s = 0; s < 2; s++) {
        t[s].id = 0, t[s].joint = -1, t[s].size = 0.2, t[s].backing = 0.05;
        t[s].pose.rot = poise_quat_about(1, POISE_PI);
        t[s].pose.pos = poise_v3(s ? 0.6 : -0.6, 1, 0);
    }
    poise_render_subframe one[1] = {{NULL, NULL, &t[0], 1, NULL, 0}};
    poise_render_subframe two[2] = {{NULL, NULL, &t[0], 1, NULL, 0},
                                    {NULL, NULL, &t[1], 1, NULL, 0}};
    uint8_t a[320 * 240], b[320 * 240], c[320 * 240];
    poise_render_frame(r, &cam, one, 1, 0, a, NULL, &err);
    one[0].tags = &t[1];
    poise_render_frame(r, &cam, one, 1, 0, b, NULL, &err);
    poise_render_frame(r, &cam, two, 2, 0, c, NULL, &err);
    int worst = 0;
    for (int i = 0; i < 320 * 240; i++) {
        int want = (a[i] + b[i] + 1) / 2, e = abs(c[i] - want);
        if (e > worst) worst = e;
    }
    check_note("motion blur of two sub-frames vs the mean of the two frames: max |diff| %d "
               "grey level(s)",
               worst);
    CHECK(worst <= 1, "blur is not the sub-frame average (%d)", worst);
    poise_renderer_destroy(r);
}

int main(void) {
    check_meshes();
    check_occlusion();
    check_determinism();
    check_blur();
    return check_done();
}
