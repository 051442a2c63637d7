/* libFuzzer harness for tag layout files (poise_layout_parse,
 * data-synthetic/layout.h).
 *
 * Contract checked on every input: a failure names the input and leaves the
 * layout empty; a success has unique ids, known joints, sizes > 0 and finite
 * placements with a unit normal, and survives a format -> parse round trip with
 * the same tags (ids, joints, family) and placements within the format's 10
 * significant digits; a subject's "body" survives it too (height, every bone),
 * and poise_layout_body builds a body from it. */
#include "fuzz_util.h"
#include "layout.h"

static int layout_close_to(double a, double b) {
    return fabs(a - b) <= 1e-8 * (1 + fabs(a) + fabs(b));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    poise_layout lay;
    poise_error err;
    if (poise_layout_parse((const char *)data, size, "fuzz.json", &lay, &err)) {
        fuzz_check_error(&err, "fuzz.json");
        if (lay.ntags || lay.tags) abort();
        return 0;
    }
    for (int i = 0; i < lay.ntags; i++) {
        const poise_layout_tag *t = &lay.tags[i];
        if (t->joint < 0 || t->joint >= POISE_JOINT_COUNT) abort();
        if (!(t->size > 0) || !isfinite(t->size)) abort();
        if (!fuzz_finite3(t->pose.pos.x, t->pose.pos.y, t->pose.pos.z)) abort();
        poise_vec3 n = poise_layout_normal(t->pose);
        if (fabs(n.x * n.x + n.y * n.y + n.z * n.z - 1) > 1e-9) abort();
        for (int j = 0; j < i; j++)
            if (lay.tags[j].id == t->id) abort();
        if (poise_layout_find(&lay, t->id) != i) abort();
    }
    char *text = poise_layout_format(&lay, &err);
    if (!text) abort();
    poise_layout back;
    if (poise_layout_parse(text, strlen(text), "fuzz-roundtrip", &back, &err)) abort();
    free(text);
    if (back.ntags != lay.ntags || strcmp(back.family, lay.family)) abort();
    for (int i = 0; i < lay.ntags; i++) {
        const poise_layout_tag *a = &lay.tags[i], *b = &back.tags[i];
        if (a->id != b->id || a->joint != b->joint || !layout_close_to(a->size, b->size) ||
            !layout_close_to(a->pose.pos.x, b->pose.pos.x) ||
            !layout_close_to(a->pose.pos.y, b->pose.pos.y) ||
            !layout_close_to(a->pose.pos.z, b->pose.pos.z))
            abort();
    }
    if (back.has_body != lay.has_body) abort();
    if (lay.has_body) {
        if (!(lay.body_height_m >= 0.5 && lay.body_height_m <= 3)) abort();
        if (!layout_close_to(lay.body_height_m, back.body_height_m)) abort();
        for (int b = 0; b < POISE_BONE_COUNT; b++)
            if (!layout_close_to(lay.bone_m[b], back.bone_m[b])) abort();
        poise_body body;
        if (poise_layout_body(&lay, &body, &err)) abort();
    }
    poise_layout_free(&back);
    poise_layout_free(&lay);
    return 0;
}
