/* libFuzzer harness for track files (poise_tracks_parse, capture/poise/tracks.h).
 *
 * Contract checked on every input: a failure names the input and leaves the
 * tracks empty; a success has rows whose frame, camera and tag id are in range
 * (camera < ncameras <= POISE_TRACKS_MAX_CAMERAS, frame < nframes) and whose
 * numbers are finite; and writing the rows (poise_tracks_save) and reading them
 * back gives the same rows (coordinates to the 1/1000 px the writer keeps, margin
 * to 1/100), the same camera count, frame count and family. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <unistd.h>

#include "fuzz_util.h"
#include "poise/tracks.h"

static int near(double a, double b, double tol) {
    return fabs(a - b) <= tol * (1 + fabs(a));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    poise_tracks t;
    poise_error err;
    if (poise_tracks_parse((const char *)data, size, "fuzz.csv", &t, &err)) {
        fuzz_check_error(&err, "fuzz.csv");
        if (t.count || t.rows) abort();
        return 0;
    }
    if (t.ncameras < 0 || t.ncameras > POISE_TRACKS_MAX_CAMERAS || t.nframes < 0) abort();
    for (size_t i = 0; i < t.count; i++) {
        const poise_track_row *r = &t.rows[i];
        if (r->frame < 0 || r->frame >= t.nframes || r->camera < 0 || r->camera >= t.ncameras ||
            r->tag_id < 0 || !isfinite(r->margin))
            abort();
        for (int k = 0; k < 4; k++)
            if (!isfinite(r->corners[k][0]) || !isfinite(r->corners[k][1])) abort();
    }
    /* Round trip through the writer (one file per process). */
    char path[64];
    snprintf(path, sizeof path, "/tmp/fuzz_tracks_%ld.csv", (long)getpid());
    poise_tracks_sort(&t);
    if (poise_tracks_save(path, &t, &err)) abort();
    poise_tracks back;
    if (poise_tracks_load(path, &back, &err)) abort();
    poise_tracks_sort(&back);
    if (back.count != t.count || back.ncameras != t.ncameras || back.nframes != t.nframes ||
        strcmp(back.family, t.family))
        abort();
    for (size_t i = 0; i < t.count; i++) {
        const poise_track_row *a = &t.rows[i], *b = &back.rows[i];
        if (a->frame != b->frame || a->camera != b->camera || a->tag_id != b->tag_id) abort();
        if (!near(a->margin, b->margin, 0.0051)) abort();
        for (int k = 0; k < 8; k++)
            if (!near(a->corners[k / 2][k % 2], b->corners[k / 2][k % 2], 0.00051)) abort();
    }
    poise_tracks_free(&back);
    poise_tracks_free(&t);
    if (t.count || t.rows) abort();
    return 0;
}
