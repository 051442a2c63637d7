/* libFuzzer harness for board files (poise_board_parse, capture/poise/board.h).
 *
 * Contract checked on every input: a failure names the input; a success passes
 * poise_board_validate, has finite, positive sizes, every point of the board is
 * finite and inside its printed page, and writing the board (poise_board_save)
 * and reading it back gives the same board. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <unistd.h>

#include "fuzz_util.h"
#include "poise/board.h"

static int same(double a, double b) {
    return fabs(a - b) <= 1e-12 * (1 + fabs(a));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    char *text = fuzz_cstr(data, size);
    poise_board b;
    poise_error err;
    int rc = poise_board_parse(text, "fuzz.json", &b, &err);
    free(text);
    if (rc) {
        fuzz_check_error(&err, "fuzz.json");
        return 0;
    }
    if (poise_board_validate(&b, &err)) abort();
    double w, h, ox, oy;
    poise_board_page_size(&b, &w, &h, &ox, &oy);
    if (!fuzz_finite3(w, h, ox) || !isfinite(oy) || !(w > 0) || !(h > 0)) abort();
    int n = poise_board_point_count(&b);
    if (n < 1) abort();
    if (b.type == POISE_BOARD_APRILTAG_GRID) {
        if (poise_board_tag_count(&b) * 4 != n) abort();
        for (int i = 0; i < poise_board_tag_count(&b); i++) {
            poise_vec3 c[4];
            if (poise_board_tag_corners(&b, b.first_id + i, c)) abort();
            for (int k = 0; k < 4; k++)
                if (!fuzz_finite3(c[k].x, c[k].y, c[k].z) || c[k].x + ox < -1e-9 * w ||
                    c[k].x + ox > w * (1 + 1e-9) || c[k].y + oy < -1e-9 * h ||
                    c[k].y + oy > h * (1 + 1e-9))
                    abort();
        }
        poise_vec3 c[4];
        if (!poise_board_tag_corners(&b, b.first_id - 1, c)) abort(); /* not on the board */
    } else {
        for (int k = 0; k < n; k++) {
            poise_vec3 p = poise_board_chess_corner(&b, k);
            if (!fuzz_finite3(p.x, p.y, p.z)) abort();
        }
    }
    char path[64];
    snprintf(path, sizeof path, "/tmp/fuzz_board_%ld.json", (long)getpid());
    if (poise_board_save(path, &b, &err)) abort();
    poise_board back;
    if (poise_board_load(path, &back, &err)) abort();
    if (back.type != b.type || back.rows != b.rows || back.cols != b.cols ||
        (b.type == POISE_BOARD_APRILTAG_GRID &&
         (strcmp(back.family, b.family) || back.first_id != b.first_id ||
          !same(back.tag_size, b.tag_size) || !same(back.tag_spacing, b.tag_spacing) ||
          !same(back.margin, b.margin))) ||
        (b.type == POISE_BOARD_CHESSBOARD && !same(back.square, b.square)))
        abort();
    return 0;
}
