/* libFuzzer harness for shape set files (poise_shape_set_parse,
 * core/poise/shape_set.h).
 *
 * Contract checked on every input: a failure names the input; a success
 * - evaluates at its range ends, at 0 (when inside) and at the middle, with and
 *   without an object, either to finite shape vectors or to an error saying so
 *   (never a "success" carrying NaN or infinity: a steep key extrapolated over a
 *   huge range overflows);
 * - writes itself as JSON (poise_shape_set_to_json) that parses back to a set
 *   writing the same JSON again (the writer and reader agree). */
#include "fuzz_util.h"
#include "poise/shape_set.h"
#include "poise/shape_solver.h"

static poise_xform set_feet[2];

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc, (void)argv;
    poise_body body;
    if (poise_body_init(&body, 1.75, NULL)) abort();
    poise_shape_params p;
    poise_shape_params_default(&body, &p);
    set_feet[0] = p.feet[0];
    set_feet[1] = p.feet[1];
    return 0;
}

static void set_check_eval(const poise_shape_set *set, double at) {
    static const poise_vec3 object = {0.3, 1.2, 0.6};
    for (int with = 0; with < 2; with++) {
        poise_shape_vector v;
        poise_error err;
        if (poise_shape_set_eval(set, at, with ? &object : NULL, set_feet, &v, &err)) {
            if (!err.message[0] || strchr(err.message, '\n')) abort();
            continue;
        }
        for (int p = 0; p < POISE_SHAPE_DIM; p++)
            if (!isfinite(v.v[p])) abort();
        if (v.has_object && !fuzz_finite3(v.object.x, v.object.y, v.object.z)) abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    char *text = fuzz_cstr(data, size);
    poise_shape_set set;
    poise_error err;
    int rc = poise_shape_set_parse(text, "fuzz.json", &set, &err);
    free(text);
    if (rc) {
        fuzz_check_error(&err, "fuzz.json");
        return 0;
    }
    double lo = set.min_intensity, hi = set.max_intensity;
    if (!(lo <= hi) || !isfinite(lo) || !isfinite(hi)) abort();
    set_check_eval(&set, lo);
    set_check_eval(&set, hi);
    set_check_eval(&set, lo / 2 + hi / 2);
    if (lo <= 0 && 0 <= hi) set_check_eval(&set, 0);

    char *json = poise_shape_set_to_json(&set);
    if (!json) abort();
    poise_shape_set back;
    if (poise_shape_set_parse(json, "fuzz-roundtrip", &back, &err)) abort();
    char *again = poise_shape_set_to_json(&back);
    if (!again || strcmp(json, again)) abort();
    free(json);
    free(again);
    return 0;
}
