/* libFuzzer harness for edit files (poise_edit_parse, core/poise/edit.h).
 *
 * Context as `poise restyle` gives it: 30 frames/s, relative set paths resolved
 * in a directory that does not exist, and one non-canonical joint name
 * ("SourceHand") known to the resolver. Contract checked on every input: a
 * failure names the input and leaves the edit empty; a success has
 * - intensity curves that pass poise_curve_check, and for shape-set layers
 *   values inside the set's range at every key and between keys (so
 *   poise_shape_set_eval succeeds there);
 * - reach and gaze windows with finite, ordered frames and weights in [0, 1];
 * - a finite exaggeration factor. */
#include "fuzz_util.h"
#include "poise/edit.h"
#include "poise/shape_solver.h"

#define EDIT_NAME "/nonexistent-poise-fuzz/edit.json"

static poise_xform edit_feet[2];
static poise_vec3 edit_source_hand[4];

static int edit_resolve(void *user, const char *name, const poise_vec3 **track) {
    (void)user;
    if (strcmp(name, "SourceHand")) return -1;
    *track = edit_source_hand;
    return 0;
}

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc, (void)argv;
    poise_body body;
    if (poise_body_init(&body, 1.75, NULL)) abort();
    poise_shape_params p;
    poise_shape_params_default(&body, &p);
    edit_feet[0] = p.feet[0];
    edit_feet[1] = p.feet[1];
    return 0;
}

static void edit_check_curve(const poise_curve *c, const poise_layer *layer) {
    poise_error err;
    if (poise_curve_check(c, &err)) abort();
    for (int k = 0; k < c->nkeys; k++) {
        double at[2] = {c->key[k].at, k + 1 < c->nkeys ? (c->key[k].at + c->key[k + 1].at) / 2
                                                       : c->key[k].at + 1};
        for (int s = 0; s < 2; s++) {
            double v = poise_curve_eval(c, at[s]);
            if (!isfinite(v)) abort();
            if (layer && layer->kind == POISE_LAYER_SET) {
                poise_shape_vector out;
                if (v < layer->set.min_intensity || v > layer->set.max_intensity) abort();
                if (poise_shape_set_eval(&layer->set, v, NULL, edit_feet, &out, &err)) abort();
            }
        }
    }
}

static void edit_check_window(const poise_window *w) {
    if (!isfinite(w->first) || !isfinite(w->last) || w->first > w->last) abort();
    if (!(w->blend_in >= 0) || !(w->blend_out >= 0)) abort();
    double probe[3] = {w->first, (w->first + w->last) / 2, w->last + w->blend_out / 2};
    for (int i = 0; i < 3; i++) {
        double x = poise_window_weight(w, probe[i]);
        if (!(x >= 0 && x <= 1)) abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    poise_edit_context ctx = {1.0 / 30, edit_resolve, NULL, "/nonexistent-poise-fuzz"};
    static poise_edit edit; /* large (16 shape sets): keep it off the stack */
    poise_error err;
    if (poise_edit_parse((const char *)data, size, EDIT_NAME, &ctx, &edit, &err)) {
        fuzz_check_error(&err, EDIT_NAME);
        if (edit.nlayers || edit.nreach || edit.ngaze || edit.exaggerate != 1) abort();
        return 0;
    }
    if (edit.nlayers < 0 || edit.nlayers > POISE_EDIT_MAX_LAYERS) abort();
    for (int l = 0; l < edit.nlayers; l++)
        edit_check_curve(&edit.layer[l].intensity, &edit.layer[l]);
    for (int r = 0; r < edit.nreach; r++)
        edit_check_window(&edit.reach[r].window);
    for (int g = 0; g < edit.ngaze; g++) {
        edit_check_window(&edit.gaze[g].window);
        if (!(edit.gaze[g].weight >= 0 && edit.gaze[g].weight <= 1)) abort();
    }
    if (!isfinite(edit.exaggerate)) abort();
    return 0;
}
