/* Edit files: the shipped examples parse to what they say; every kind of bad
 * input gives a message with line and column; curves and windows evaluate as
 * documented. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "poise/edit.h"

static int parse(const char *text, poise_edit *e, poise_error *err) {
    poise_edit_context ctx = {1.0 / 30, NULL, NULL, NULL};
    return poise_edit_parse(text, strlen(text), "t.json", &ctx, e, err);
}

static void expect_error(const char *text, const char *want, const char *what) {
    poise_edit e;
    poise_error err;
    int rc = parse(text, &e, &err);
    CHECK(rc != 0, "%s: accepted", what);
    if (rc) {
        CHECK(strstr(err.message, want) != NULL, "%s: message '%s' lacks '%s'", what, err.message,
              want);
        check_note("%s -> %s", what, err.message);
    }
}

int main(void) {
    const char *src = check_env("POISE_SOURCE_DIR");
    poise_edit e;
    poise_error err;
    poise_edit_context ctx = {1.0 / 30, NULL, NULL, NULL};
    const char *ex[] = {"tired-walk.json", "reach-and-look.json", "exaggerate.json",
                        "low-level.json"};
    for (int i = 0; i < 4; i++) {
        char rel[128];
        snprintf(rel, sizeof rel, "docs/examples/edits/%s", ex[i]);
        int rc = poise_edit_load(check_path(src, rel), &ctx, &e, &err);
        CHECK(rc == 0, "%s: %s", ex[i], err.message);
    }
    /* tired-walk: seconds -> frames at 30 fps. */
    CHECK(poise_edit_load(check_path(src, "docs/examples/edits/tired-walk.json"), &ctx, &e, &err) ==
              0,
          "%s", err.message);
    CHECK(e.nlayers == 2 && e.layer[0].kind == POISE_LAYER_SET &&
              !strcmp(e.layer[0].set.name, "posture"),
          "tired-walk: posture layer + balance");
    CHECK_NEAR(e.layer[0].intensity.key[1].at, 30, 1e-9, "1 s = frame 30");
    CHECK_NEAR(poise_curve_eval(&e.layer[0].intensity, 15), -0.4, 1e-12, "ease-in-out midpoint");
    CHECK_NEAR(poise_curve_eval(&e.layer[0].intensity, 100), -0.8, 1e-12,
               "held after the last key");
    CHECK_NEAR(e.layer[1].params.v[POISE_SP_SHIFT_Z], -0.03, 1e-12, "balance shift z");
    /* reach-and-look: joint target resolved to a canonical point. */
    CHECK(poise_edit_load(check_path(src, "docs/examples/edits/reach-and-look.json"), &ctx, &e,
                          &err) == 0,
          "%s", err.message);
    CHECK(e.nreach == 1 && e.reach[0].side == POISE_LEFT && e.reach[0].window.first == 40 &&
              e.reach[0].window.last == 80,
          "reach parsed");
    CHECK(e.ngaze == 1 && e.gaze[0].target.kind == POISE_POINT_JOINT &&
              e.gaze[0].target.target == POISE_WRIST_L,
          "gaze at a joint");
    CHECK_NEAR(poise_window_weight(&e.reach[0].window, 34), 0.5, 1e-12, "blend-in midpoint");
    CHECK_NEAR(poise_window_weight(&e.reach[0].window, 60), 1, 0, "hold");
    CHECK_NEAR(poise_window_weight(&e.reach[0].window, 93), 0, 0, "after the blend-out");
    /* exaggerate */
    CHECK(poise_edit_load(check_path(src, "docs/examples/edits/exaggerate.json"), &ctx, &e, &err) ==
              0,
          "%s", err.message);
    CHECK(e.exaggerate == 1.5 && e.about_mean == 0, "exaggerate 1.5 about neutral");
    /* low-level with a hold key */
    CHECK(poise_edit_load(check_path(src, "docs/examples/edits/low-level.json"), &ctx, &e, &err) ==
              0,
          "%s", err.message);
    CHECK(e.layer[0].kind == POISE_LAYER_PARAMS &&
              e.layer[0].params.states[POISE_ST_SAGITTAL_CLASS] == POISE_SPINE_SMALL_C,
          "params layer with a class");
    CHECK_NEAR(poise_curve_eval(&e.layer[0].intensity, 60), 1, 0, "hold key");

    /* Errors, each with line:column. */
    expect_error("{\n  \"layers\": [\n    {\"set\": \"posture\" \"intensity\": 1}\n  ]\n}\n",
                 "t.json:3:", "malformed JSON");
    expect_error("{\"layers\": [{\"set\": \"slouchy\", \"intensity\": 1}]}", "unknown shape set",
                 "unknown set");
    expect_error(
        "{\"layers\": [{\"set\": \"posture\",\n \"intensity\": [{\"at\": 10, \"value\": 0}, "
        "{\"at\": 5, \"value\": 1}]}]}",
        "t.json:2:", "keys out of order (position)");
    expect_error("{\"layers\": [{\"set\": \"posture\", \"intensity\": [{\"at\": 10, \"value\": 0}, "
                 "{\"at\": 5, \"value\": 1}]}]}",
                 "out of order", "keys out of order");
    expect_error(
        "{\"reach\": [{\"hand\": \"left\", \"target\": \"left_pinky\", \"frames\": [1, 2]}]}",
        "unknown joint 'left_pinky'", "unknown target joint");
    expect_error("{\"layers\": [{\"set\": \"posture\", \"intensity\": 4}]}", "outside the range",
                 "intensity outside the set's range");
    expect_error("{\"layers\": [{\"set\": \"posture\", \"params\": {}}]}", "exactly one",
                 "set and params");
    expect_error("{\"reach\": [{\"hand\": \"middle\", \"target\": [0, 1, 0], \"frames\": [1, 2]}]}",
                 "left or right", "bad hand");
    expect_error("{\"gaze\": [{\"target\": [0, 1, 0], \"frames\": [9, 2]}]}", "before first",
                 "empty frame range");
    expect_error("{\"layerz\": []}", "unknown key 'layerz'", "unknown key");
    expect_error("{\"layers\": [{\"params\": {\"slump\": 1}}]}", "unknown parameter 'slump'",
                 "unknown parameter");
    expect_error("{\"unit\": \"minutes\"}", "frames or seconds", "bad unit");
    CHECK(poise_edit_load("/nonexistent/edit.json", &ctx, &e, &err) != 0 &&
              strstr(err.message, "/nonexistent/edit.json"),
          "missing file named");
    return check_done();
}
