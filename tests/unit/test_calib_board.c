/* Calibration boards (capture/poise/board.h). Checks:
 * 1. A rendered AprilTag grid page, detected with poise's detector: every tag found
 *    with its id, corners within 0.3 px of the board geometry mapped to pixels
 *    (page pixel = (board point + origin) * dpi / 0.0254 - 0.5, pixel centres), so
 *    board frame, id layout, corner order, renderer and pixel convention agree.
 * 2. Board files: round trip; syntax errors with line:column; unknown keys, missing
 *    keys, too-small spacing, ids outside the family all refused naming the problem.
 * 3. The floor rotation maps board (u, v, 0) to world (u, 0, v) and the printed face
 *    normal (-z) to world +Y.
 * The files of tests/fuzz/regressions/board/ are replayed through the fuzz
 * harness's contract by unit.fuzz_regressions. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/board.h"
#include "poise/tags.h"

static void rendered_grid(void) {
    poise_board b;
    poise_error err;
    /* 254 dpi = 10 px/mm: cells (4 mm), gaps and margins fall on pixel boundaries,
     * so hard-edged rendering is exact and the comparison tests geometry alone. */
    CHECK(poise_board_make_grid(&b, "tag36h11", 3, 4, 0.032, 0.008, &err) == 0, "make: %s",
          err.message);
    b.first_id = 10;
    const double dpi = 254;
    poise_image page;
    CHECK(poise_board_render(&b, dpi, &page, &err) == 0, "render: %s", err.message);
    double pw, ph, ox, oy;
    poise_board_page_size(&b, &pw, &ph, &ox, &oy);
    const double ppm = dpi / 0.0254;
    check_note("grid 3x4 page %.4f x %.4f m -> %d x %d px at %g dpi", pw, ph, page.width,
               page.height, dpi);
    CHECK(page.width == (int)lround(pw * ppm) && page.height == (int)lround(ph * ppm), "page size");

    poise_tag_options o;
    poise_tag_options_default(&o);
    poise_tag_detector *det;
    CHECK(poise_tag_detector_create(&o, &det, &err) == 0, "create: %s", err.message);
    poise_tag_list list = {0};
    CHECK(poise_tag_detect(det, &page, &list, &err) == 0, "detect: %s", err.message);
    CHECK(list.count == 12, "%zu tags detected on the page, expected 12", list.count);
    double worst = 0;
    int seen[12] = {0};
    for (size_t i = 0; i < list.count; i++) {
        const poise_tag_detection *t = &list.items[i];
        poise_vec3 c[4];
        if (poise_board_tag_corners(&b, t->id, c)) {
            CHECK(0, "detected id %d is not on the board", t->id);
            continue;
        }
        seen[t->id - 10]++;
        for (int k = 0; k < 4; k++) {
            double ex = t->corners[k][0] - ((c[k].x + ox) * ppm - 0.5);
            double ey = t->corners[k][1] - ((c[k].y + oy) * ppm - 0.5);
            worst = fmax(worst, hypot(ex, ey));
        }
    }
    for (int i = 0; i < 12; i++)
        CHECK(seen[i] == 1, "id %d seen %d times", 10 + i, seen[i]);
    check_note("rendered board: worst corner vs board geometry %.3f px", worst);
    CHECK_NEAR(worst, 0.0, 0.3, "board corner vs geometry (px)");
    poise_tag_list_free(&list);
    poise_tag_detector_free(det);
    poise_image_free(&page);

    /* The chessboard renders and its page is (cols+1) x (rows+1) squares + margins. */
    poise_board cb;
    CHECK(poise_board_make_chessboard(&cb, 9, 6, 0.02, &err) == 0, "chessboard");
    CHECK(poise_board_render(&cb, 100, &page, &err) == 0, "render chessboard: %s", err.message);
    /* centre of square (0,0) (black, like the corner square (-1,-1)); one square to
     * the left is square (-1, 0): white */
    int px = (int)lround((0.04 + 0.01) * 100 / 0.0254), sq = (int)lround(0.02 * 100 / 0.0254);
    CHECK(page.data[px * page.stride + px] == 0 && page.data[px * page.stride + px - sq] == 255,
          "chessboard squares alternate around the first inner corner");
    poise_image_free(&page);
}

static void expect_parse_error(const char *text, const char *want) {
    poise_board b;
    poise_error err;
    CHECK(poise_board_parse(text, "b.json", &b, &err) != 0, "accepted: %s", text);
    CHECK(strstr(err.message, want) != NULL, "message '%s' lacks '%s'", err.message, want);
}

static void files(void) {
    poise_board b, c;
    poise_error err;
    CHECK(poise_board_make_grid(&b, "tag36h11", 4, 6, 0.05, 0.0125, &err) == 0, "make");
    b.first_id = 3, b.margin = 0.02;
    const char *path = check_path(check_env("POISE_TMP"), "board_rt.json");
    CHECK(poise_board_save(path, &b, &err) == 0, "save: %s", err.message);
    CHECK(poise_board_load(path, &c, &err) == 0, "load: %s", err.message);
    CHECK(c.rows == 4 && c.cols == 6 && c.first_id == 3 && c.tag_size == 0.05 &&
              c.tag_spacing == 0.0125 && c.margin == 0.02 && !strcmp(c.family, "tag36h11"),
          "round trip");
    poise_vec3 k[4];
    CHECK(poise_board_tag_corners(&c, 3 + 7, k) == 0, "tag 10 on board");
    /* tag 10 = r 1, c 1: centre (0.0625 + 0.025, same) */
    CHECK_NEAR(k[0].x, 0.0625, 1e-12, "tag (1,1) bottom-left x");
    CHECK_NEAR(k[0].y, 0.1125, 1e-12, "tag (1,1) bottom-left y");
    CHECK(poise_board_tag_corners(&c, 2, k) != 0 && poise_board_tag_corners(&c, 27, k) != 0,
          "ids outside the board");

    CHECK(poise_board_parse("{\"type\": \"chessboard\", \"cols\": 9, \"rows\": 6, \"square\": "
                            "0.025}",
                            "c.json", &c, &err) == 0,
          "chessboard: %s", err.message);
    CHECK(c.type == POISE_BOARD_CHESSBOARD && poise_board_point_count(&c) == 54, "54 corners");
    poise_vec3 p = poise_board_chess_corner(&c, 10);
    CHECK(p.x == 0.025 && p.y == 0.025, "corner 10 = (1, 1) squares");

    expect_parse_error("{\"type\": \"apriltag_grid\",\n \"rows\": 4,, }", "b.json:2:");
    expect_parse_error("{\"type\": \"apriltag_grid\", \"rows\": 4, \"cols\": 6, \"tag_size\": "
                       "0.05, \"tag_spacing\": 0.0125, \"colour\": 1}",
                       "unknown key \"colour\"");
    expect_parse_error(
        "{\"type\": \"apriltag_grid\", \"rows\": 4, \"cols\": 6, \"tag_size\": 0.05}",
        "missing key \"tag_spacing\"");
    expect_parse_error("{\"type\": \"apriltag_grid\", \"rows\": 4, \"cols\": 6, \"tag_size\": "
                       "0.05, \"tag_spacing\": 0.005}",
                       "tag_spacing");
    expect_parse_error("{\"type\": \"apriltag_grid\", \"family\": \"tag16h5\", \"rows\": 6, "
                       "\"cols\": 6, \"tag_size\": 0.05, \"tag_spacing\": 0.02}",
                       "do not fit family tag16h5");
    expect_parse_error("{\"type\": \"circles\"}", "unknown board type");
    expect_parse_error("{\"type\": \"chessboard\", \"cols\": 9, \"rows\": 6, \"square\": -1}",
                       "square");
    CHECK(poise_board_load("/nonexistent/board.json", &c, &err) != 0 &&
              strstr(err.message, "/nonexistent/board.json"),
          "missing file names the path");
}

static void floor_frame(void) {
    poise_mat3 R = poise_board_floor_rotation();
    poise_vec3 w = poise_mat3_apply(R, poise_v3(0.3, 0.2, 0));
    CHECK(w.x == 0.3 && w.y == 0 && w.z == 0.2, "board (u, v, 0) -> world (u, 0, v)");
    poise_vec3 n = poise_mat3_apply(R, poise_v3(0, 0, -1));
    CHECK(n.y == 1, "printed face normal -> world +Y");
    poise_mat3 I = poise_mat3_mul(R, poise_mat3_transpose(R));
    double det = R.m[0] * (R.m[4] * R.m[8] - R.m[5] * R.m[7]) -
                 R.m[1] * (R.m[3] * R.m[8] - R.m[5] * R.m[6]) +
                 R.m[2] * (R.m[3] * R.m[7] - R.m[4] * R.m[6]);
    CHECK(I.m[0] == 1 && I.m[4] == 1 && I.m[8] == 1 && det == 1, "proper rotation");
}

int main(void) {
    rendered_grid();
    files();
    floor_frame();
    return check_done();
}
