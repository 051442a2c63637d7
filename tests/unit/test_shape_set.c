/* Shape sets: interpolation through keys and extrapolation, curves (onset, ease,
 * bias), directions from the object, state switches, anticipation, seeded
 * perturbations, JSON errors with line and column, round trips, built-ins and
 * the example files; the low-level parameter file; and continuity of the solved
 * poses in intensity (no joint moves more than 2 deg per 0.01 except at declared
 * switches). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "check.h"
#include "poise/shape_set.h"

static poise_body body;
static poise_xform feet[2];

static const char custom[] =
    "{\n"
    "  \"name\": \"custom\",\n"
    "  \"intensity\": [-2, 3],\n"
    "  \"states\": {\"coronal_class\": \"small-s\"},\n"
    "  \"keys\": [\n"
    "    {\"at\": 1, \"values\": {\"sagittal\": 0.4, \"knee_l\": 0.5, \"coronal\": 0.2, "
    "\"elbow_l\": 1.0,\n"
    "                           \"transverse\": 0.3, \"shift_x\": 0.05}},\n"
    "    {\"at\": 2, \"values\": {\"sagittal\": 1.0}},\n"
    "    {\"at\": -1, \"values\": {\"sagittal\": -0.2}}\n"
    "  ],\n"
    "  \"curves\": {\"knee_l\": {\"kind\": \"linear\", \"onset\": 0.5},\n"
    "             \"coronal\": {\"kind\": \"ease-in\"}, \"elbow_l\": {\"bias\": 0.75}},\n"
    "  \"directions\": {\"transverse\": \"x\", \"shift_x\": \"-z\"},\n"
    "  \"switches\": [{\"state\": \"sagittal_class\", \"at\": 0.5, \"below\": \"large-s\", "
    "\"above\": "
    "\"large-c\"}]\n"
    "}\n";

static poise_shape_vector eval(const poise_shape_set *s, double i, const poise_vec3 *obj) {
    poise_shape_vector v;
    poise_error err;
    CHECK(poise_shape_set_eval(s, i, obj, feet, &v, &err) == 0, "eval %g: %s", i, err.message);
    return v;
}

static void mechanism(void) {
    poise_error err;
    poise_shape_set s;
    CHECK(poise_shape_set_parse(custom, "custom.json", &s, &err) == 0, "%s", err.message);
    poise_vec3 left = poise_v3(2, 1.2, 0), front = poise_v3(0, 1.2, 2);
    /* keys, interpolation from the origin, extrapolation beyond */
    CHECK_NEAR(eval(&s, 1, &left).v[POISE_SP_SAGITTAL], 0.4, 1e-12, "value at key 1");
    CHECK_NEAR(eval(&s, 0.5, &left).v[POISE_SP_SAGITTAL], 0.2, 1e-12, "half way from the origin");
    CHECK_NEAR(eval(&s, 1.5, &left).v[POISE_SP_SAGITTAL], 0.7, 1e-12, "between keys 1 and 2");
    CHECK_NEAR(eval(&s, 3, &left).v[POISE_SP_SAGITTAL], 1.6, 1e-12, "extrapolated beyond key 2");
    CHECK_NEAR(eval(&s, -2, &left).v[POISE_SP_SAGITTAL], -0.4, 1e-12, "negative side extrapolated");
    CHECK_NEAR(eval(&s, 0, &left).v[POISE_SP_SAGITTAL], 0.0, 0, "origin");
    /* curves: onset keeps the knee straight until half way; ease-in; bias */
    CHECK(eval(&s, 0.4, &left).v[POISE_SP_KNEE_L] == 0, "knee 0 before the onset");
    CHECK_NEAR(eval(&s, 0.75, &left).v[POISE_SP_KNEE_L], 0.25, 1e-12,
               "knee half way after the onset");
    CHECK_NEAR(eval(&s, 1.5, &left).v[POISE_SP_KNEE_L], 1.0, 1e-12,
               "knee extrapolated with the ramp's slope");
    CHECK_NEAR(eval(&s, 0.5, &left).v[POISE_SP_CORONAL], 0.05, 1e-12, "ease-in: u^2");
    CHECK_NEAR(eval(&s, 2, &left).v[POISE_SP_CORONAL], 0.6, 1e-12,
               "ease-in continues with slope 2");
    double b = eval(&s, 0.5, &left).v[POISE_SP_ELBOW_L];
    CHECK_NEAR(b, 0.75, 1e-12, "bias(0.75) at half intensity is 0.75");
    /* directions */
    CHECK_NEAR(eval(&s, 1, &left).v[POISE_SP_TRANSVERSE], 0.3, 1e-9,
               "x factor 1 for an object on the left");
    CHECK_NEAR(eval(&s, 1, &front).v[POISE_SP_TRANSVERSE], 0.0, 1e-9, "x factor 0 in front");
    CHECK_NEAR(eval(&s, 1, &front).v[POISE_SP_SHIFT_X], -0.05, 1e-9, "-z factor -1 in front");
    /* switches */
    CHECK(eval(&s, 0.4, &left).states[POISE_ST_SAGITTAL_CLASS] == POISE_SPINE_LARGE_S,
          "below the switch");
    CHECK(eval(&s, 0.5, &left).states[POISE_ST_SAGITTAL_CLASS] == POISE_SPINE_LARGE_C,
          "at/above the switch");
    CHECK(eval(&s, 0.4, &left).states[POISE_ST_CORONAL_CLASS] == POISE_SPINE_SMALL_S,
          "constant state");
    double at[8];
    CHECK(poise_shape_set_switch_points(&s, at) == 1 && at[0] == 0.5, "declared switch points");
    /* range */
    poise_shape_vector v;
    CHECK(poise_shape_set_eval(&s, 3.5, &left, feet, &v, &err) != 0, "above range rejected: %s",
          err.message);

    /* anticipation: no negative keys -> -a * v(|i|) */
    poise_shape_set r;
    poise_shape_set_builtin("recoil", &r, &err);
    poise_shape_vector pos = eval(&r, 0.6, &front), neg = eval(&r, -0.6, &front);
    double worst = 0;
    for (int p = 0; p < POISE_SHAPE_DIM; p++)
        worst = fmax(worst, fabs(neg.v[p] + r.anticipation * pos.v[p]));
    CHECK(worst < 1e-12 && r.anticipation > 0, "recoil -0.6 = -%.2f x recoil 0.6 (%g)",
          r.anticipation, worst);
    poise_shape_vector an;
    poise_shape_vector_anticipate(&pos, 0.5, &an);
    CHECK_NEAR(an.v[POISE_SP_SHIFT_Z], -0.5 * pos.v[POISE_SP_SHIFT_Z], 1e-15, "anticipate API");

    /* perturbations: deterministic, bounded, only where the set drives */
    poise_shape_vector p1, p2, p3;
    poise_shape_vector_perturb(&pos, 42, 0.1, &r, &p1);
    poise_shape_vector_perturb(&pos, 42, 0.1, &r, &p2);
    poise_shape_vector_perturb(&pos, 43, 0.1, &r, &p3);
    int same = 1, differs = 0, bounded = 1, undriven = 1;
    for (int p = 0; p < POISE_SHAPE_DIM; p++) {
        same &= p1.v[p] == p2.v[p];
        differs |= p1.v[p] != p3.v[p];
        bounded &= fabs(p1.v[p] - pos.v[p]) <= 0.1 * (fabs(pos.v[p]) + 0.05) + 1e-15;
        if (!poise_shape_set_drives(&r, p)) undriven &= p1.v[p] == pos.v[p];
    }
    CHECK(same && differs && bounded && undriven,
          "perturb: same seed %d, other seed differs %d, bounded %d, "
          "undriven untouched %d",
          same, differs, bounded, undriven);
}

static void json_errors(void) {
    poise_error err;
    poise_shape_set s;
    const char *syntax = "{\n  \"name\": \"x\",\n  \"intensity\": [0, 1]\n  \"keys\": []\n}\n";
    CHECK(poise_shape_set_parse(syntax, "a.json", &s, &err) != 0, "syntax error");
    check_note("syntax: %s", err.message);
    CHECK(!strncmp(err.message, "a.json:4:", 9), "syntax error names line 4");
    const char *sem = "{\n  \"name\": \"x\",\n  \"intensity\": [0, 1],\n  \"keys\": [\n    "
                      "{\"at\": 1, \"values\": "
                      "{\"wobble\": 1}}\n  ]\n}\n";
    CHECK(poise_shape_set_parse(sem, "b.json", &s, &err) != 0, "unknown parameter");
    check_note("semantic: %s", err.message);
    CHECK(!strncmp(err.message, "b.json:5:26:", 12) && strstr(err.message, "wobble"),
          "semantic error at 5:26");
    const char *cls =
        "{\"name\": \"x\", \"intensity\": [0, 1], \"states\": {\"sagittal_class\": \"wavy\"}, "
        "\"keys\": [{\"at\": 1, \"values\": {}}]}";
    CHECK(poise_shape_set_parse(cls, "c.json", &s, &err) != 0, "unknown class");
    check_note("class: %s", err.message);
    const char *rng =
        "{\"name\": \"x\", \"intensity\": [1, 2], \"keys\": [{\"at\": 1, \"values\": {}}]}";
    CHECK(poise_shape_set_parse(rng, "d.json", &s, &err) != 0, "range must contain 0");
    CHECK(poise_shape_set_load("/nonexistent/set.json", &s, &err) != 0, "missing file");
}

static void round_trip_and_files(void) {
    poise_error err;
    for (int i = 0; i < poise_shape_set_builtin_count(); i++) {
        poise_shape_set a, b;
        CHECK(poise_shape_set_builtin(poise_shape_set_builtin_name(i), &a, &err) == 0, "%s",
              err.message);
        char *text = poise_shape_set_to_json(&a);
        CHECK(text && poise_shape_set_parse(text, "rt", &b, &err) == 0, "round trip %s: %s", a.name,
              err.message);
        double worst = 0;
        poise_vec3 obj = poise_v3(0.7, 1.3, 0.4);
        for (double t = a.min_intensity; t <= a.max_intensity; t += 0.125) {
            poise_shape_vector va = eval(&a, t, &obj), vb = eval(&b, t, &obj);
            for (int p = 0; p < POISE_SHAPE_DIM; p++)
                worst = fmax(worst, fabs(va.v[p] - vb.v[p]));
            for (int k = 0; k < POISE_SHAPE_STATE_COUNT; k++)
                CHECK(va.states[k] == vb.states[k], "%s states round trip", a.name);
        }
        CHECK(worst < 1e-12, "%s: JSON round trip evaluates the same (%g)", a.name, worst);
        free(text);
    }
    const char *src = check_env("POISE_SOURCE_DIR");
    const char *files[] = {"docs/examples/shape-slovenly.json", "docs/examples/shape-glance.json"};
    for (int i = 0; i < 2; i++) {
        poise_shape_set s;
        CHECK(poise_shape_set_load(check_path(src, files[i]), &s, &err) == 0, "%s", err.message);
    }
    poise_shape_params p;
    poise_shape_params_default(&body, &p);
    CHECK(poise_shape_params_load(check_path(src, "docs/examples/params-reach.json"), &p, &err) ==
              0,
          "%s", err.message);
    CHECK(p.dominant == POISE_LEFT && p.reach[POISE_RIGHT].active &&
              p.amp[POISE_AMP_ABDOMEN_X].fixed && p.torso.coronal_class == POISE_SPINE_LARGE_S,
          "params file applied");
    /* params -> JSON -> params is the identity */
    json_t *j = poise_shape_params_to_json(&p);
    char *t = j ? json_dumps(j, 0) : NULL;
    json_decref(j);
    poise_shape_params q;
    poise_shape_params_default(&body, &q);
    CHECK(t && poise_shape_params_parse(t, "rt", &q, &err) == 0, "params round trip: %s",
          err.message);
    CHECK(!memcmp(&q.torso, &p.torso, sizeof q.torso) &&
              q.reach[1].target.z == p.reach[1].target.z && q.balance.u == p.balance.u &&
              q.amp[POISE_AMP_SAGITTAL].asymmetry == 0.3,
          "params round trip keeps values");
    free(t);
    CHECK(poise_shape_params_parse("{\"sagittal\": \"much\"}", "e", &q, &err) != 0,
          "type error: %s", err.message);
    CHECK(poise_shape_params_parse("{\"wobble\": 1}", "e", &q, &err) != 0, "unknown key: %s",
          err.message);
    CHECK(poise_shape_params_parse("{\n\"sagittal\": 1,\n}", "e.json", &q, &err) != 0 &&
              !strncmp(err.message, "e.json:3:", 9),
          "params syntax error with line: %s", err.message);
}

/* Max |angle difference| over all rotational DOFs and the root orientation. */
static double pose_step(const poise_pose *a, const poise_pose *b) {
    double m = poise_quat_angle_between(a->root_rot, b->root_rot);
    for (int i = 0; i < POISE_ANGLE_COUNT; i++)
        m = fmax(m, fabs(a->angle[i] - b->angle[i]));
    return m;
}

static void continuity(void) {
    poise_error err;
    const poise_vec3 objects[2] = {{0.6, 1.3, 0.8}, {-0.7, 1.1, 0.5}};
    for (int s = 0; s < poise_shape_set_builtin_count(); s++) {
        poise_shape_set set;
        poise_shape_set_builtin(poise_shape_set_builtin_name(s), &set, &err);
        double at[POISE_SHAPE_MAX_SWITCHES];
        int nsw = poise_shape_set_switch_points(&set, at);
        double worst = 0, worst_i = 0;
        int steps = 0, skipped = 0, failed = 0;
        for (int o = 0; o < 2; o++) {
            poise_shape_state st;
            poise_shape_state_reset(&st);
            poise_pose prev;
            int have = 0;
            int n = (int)llround((set.max_intensity - set.min_intensity) / 0.01);
            for (int k = 0; k <= n; k++) {
                double i = set.min_intensity + 0.01 * k, ip = i - 0.01;
                poise_shape_params base, q;
                poise_shape_params_default(&body, &base);
                poise_shape_vector v;
                poise_shape_result r;
                if (poise_shape_set_eval(&set, i, &objects[o], base.feet, &v, &err)) {
                    failed++;
                    continue;
                }
                poise_shape_vector_apply(&v, &base, &q);
                if (poise_shape_solve(&body, &q, &st, &r, &err)) {
                    failed++;
                    have = 0;
                    continue;
                }
                if (have) {
                    int crosses = 0;
                    for (int w = 0; w < nsw; w++)
                        if (ip < at[w] - 1e-9 && i >= at[w] - 1e-9) crosses = 1;
                    if (crosses) {
                        skipped++;
                    } else {
                        double d = pose_step(&prev, &r.pose);
                        steps++;
                        if (d > worst) worst = d, worst_i = i;
                    }
                }
                prev = r.pose;
                have = 1;
            }
        }
        check_note(
            "%s: %d steps of 0.01, largest joint step %.3f deg (at %.2f), %d steps across declared "
            "switches skipped, %d solve failures",
            set.name, steps, worst / POISE_DEG, worst_i, skipped, failed);
        CHECK(failed == 0, "%s: every intensity solves", set.name);
        CHECK(worst <= 2 * POISE_DEG, "%s: no joint moves more than 2 deg per 0.01 (%.3f deg)",
              set.name, worst / POISE_DEG);
    }
}

int main(void) {
    poise_error err;
    poise_body_init(&body, 1.75, &err);
    poise_pose rest;
    poise_pose_rest(&body, &rest);
    poise_lower_body_feet(&body, &rest, feet);
    mechanism();
    json_errors();
    round_trip_and_files();
    continuity();
    return check_done();
}
