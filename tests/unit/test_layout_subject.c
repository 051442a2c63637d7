/* A fitted subject in the layout format (data-synthetic/layout.h, "body"): the
 * proportions survive format -> parse (every bone within 1e-9 m, the rebuilt
 * body's joint offsets within 1e-9 m of the original's), a plain layout has no
 * body, and bad bodies (unknown bone, height out of range, a length of 0,
 * unknown key) fail with the file's line. */
#include <stdlib.h>
#include <string.h>

#include "../check.h"
#include "layout.h"

static const char *const plain = "{\"tags\": [{\"id\": 3, \"segment\": \"chest\", \"size\": 0.14,\n"
                                 "  \"position\": [0, 0.1, 0.13], \"normal\": [0, 0, 1],\n"
                                 "  \"up\": [0, 1, 0]}]}\n";

static void expect_error(const char *text, const char *want, const char *what) {
    poise_layout l;
    poise_error err;
    int rc = poise_layout_parse(text, strlen(text), "subject.json", &l, &err);
    CHECK(rc != 0, "%s: accepted", what);
    if (rc) {
        CHECK(strstr(err.message, want) != NULL, "%s: '%s' lacks '%s'", what, err.message, want);
        CHECK(strncmp(err.message, "subject.json:", 13) == 0, "%s: '%s' has no file:line", what,
              err.message);
        check_note("%s -> %s", what, err.message);
    }
}

int main(void) {
    poise_error err;
    poise_layout l;
    CHECK(poise_layout_parse(plain, strlen(plain), "plain.json", &l, &err) == 0, "%s", err.message);
    CHECK(!l.has_body, "a plain layout has a body");
    poise_body body;
    CHECK(poise_layout_body(&l, &body, &err) != 0, "poise_layout_body without a body succeeded");

    /* A calibrated-looking body: 1.68 m, some bones changed by a few per cent. */
    poise_body fitted;
    CHECK(poise_body_init(&fitted, 1.68, &err) == 0, "%s", err.message);
    for (int b = 0; b < POISE_BONE_COUNT; b++)
        poise_body_set_length(&fitted, b, poise_body_length(&fitted, b) * (1 + 0.01 * (b % 5 - 2)),
                              NULL);
    poise_layout_set_body(&l, &fitted);
    char *text = poise_layout_format(&l, &err);
    CHECK(text != NULL, "%s", err.message);
    poise_layout back;
    CHECK(text && poise_layout_parse(text, strlen(text), "formatted", &back, &err) == 0, "%s",
          err.message);
    CHECK(back.has_body, "the formatted subject lost its body");
    CHECK(poise_layout_body(&back, &body, &err) == 0, "%s", err.message);
    double worst_bone = 0, worst_offset = 0;
    for (int b = 0; b < POISE_BONE_COUNT; b++) {
        double d = fabs(poise_body_length(&body, b) - poise_body_length(&fitted, b));
        if (d > worst_bone) worst_bone = d;
    }
    for (int j = 0; j < POISE_JOINT_COUNT; j++) {
        double d = poise_v3_dist(body.offset[j], fitted.offset[j]);
        if (d > worst_offset) worst_offset = d;
    }
    CHECK(worst_bone <= 1e-9, "bone lengths moved %.3g m in the round trip", worst_bone);
    CHECK(worst_offset <= 1e-9, "joint offsets moved %.3g m in the round trip", worst_offset);
    check_note("subject round trip: bones within %.2g m, joint offsets within %.2g m", worst_bone,
               worst_offset);
    CHECK(back.ntags == 1 && back.tags[0].id == 3, "the tags did not survive");
    poise_layout_free(&back);
    free(text);
    poise_layout_free(&l);

    expect_error("{\"tags\": [], \"body\": {\"height_m\": 1.7, \"bones_m\": {\"tibia\": 0.4}}}",
                 "unknown bone 'tibia'", "unknown bone");
    expect_error("{\"tags\": [],\n \"body\": {\"height_m\": 17, \"bones_m\": {}}}",
                 ":2:", "height out of range");
    expect_error("{\"tags\": [], \"body\": {\"height_m\": 1.7, \"bones_m\": {\"neck\": 0}}}",
                 "neck", "zero length");
    expect_error("{\"tags\": [], \"body\": {\"height\": 1.7, \"bones_m\": {}}}", "height",
                 "unknown body key");
    expect_error("{\"tags\": [], \"body\": {\"height_m\": 1.7}}", "bones_m", "missing bones_m");
    return check_done();
}
