/* poise board: print a calibration board (AprilTag grid or chessboard) as a PNG
 * page at a given DPI, and write its board file. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"
#include "poise/board.h"

static const char board_help[] =
    "usage: poise board -o PAGE.png [BOARD.json] [grid options] [--dpi D] [--save BOARD.json]\n"
    "       poise board -o PAGE.png --chessboard 9x6 --square S [--dpi D]\n"
    "\n"
    "Renders a calibration board as a printable grey PNG with hard edges. The\n"
    "board comes from a board file (docs/calibration.md describes the format) or\n"
    "from the options below; --save writes the board file to hand to\n"
    "`poise calibrate --board`. Print at 100% scale (no 'fit to page'), then\n"
    "MEASURE one tag's black square and put that number in tag_size: a 1% error\n"
    "in tag_size is a 1% error in every distance the cameras report.\n"
    "\n"
    "options:\n"
    "  -o, --output PAGE.png  the page to write (required; written atomically)\n"
    "  --family F             tag family (default tag36h11)\n"
    "  --rows R --cols C      tags down and across (default 4 x 6)\n"
    "  --tag-size M           black square side, metres (default 0.04)\n"
    "  --spacing M            gap between black squares, metres (default tag-size/4,\n"
    "                         the least a tag36h11 border allows)\n"
    "  --first-id N           id of the top-left tag (default 0); ids run row-major\n"
    "  --margin M             white border around the pattern, metres (default:\n"
    "                         the spacing)\n"
    "  --chessboard CxR       a chessboard of C x R inner corners instead\n"
    "  --square M             chessboard square side, metres (default 0.025)\n"
    "  --dpi D                printer resolution (default 300)\n"
    "  --save BOARD.json      also write the board file\n"
    "  -h, --help             this text\n"
    "\n"
    "example (fits A4 landscape at 300 dpi):\n"
    "  poise board --rows 5 --cols 7 --tag-size 0.03 --spacing 0.009 -o board.png \\\n"
    "              --save board.json\n";

int cmd_board(int argc, char **argv) {
    const char *out = NULL, *in = NULL, *save = NULL, *family = "tag36h11";
    long rows = 4, cols = 6, first_id = 0, ccols = 0, crows = 0;
    double tag = 0.04, spacing = -1, margin = -1, square = 0.025, dpi = 300;
    int chess = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has = i + 1 < argc;
        if (cli_is_help(a)) {
            fputs(board_help, stdout);
            return 0;
        } else if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && has) {
            out = argv[++i];
        } else if (!strcmp(a, "--family") && has) {
            family = argv[++i];
        } else if (!strcmp(a, "--rows") && has) {
            if (cli_parse_int(a, argv[++i], 1, 1000, &rows)) return 1;
        } else if (!strcmp(a, "--cols") && has) {
            if (cli_parse_int(a, argv[++i], 1, 1000, &cols)) return 1;
        } else if (!strcmp(a, "--first-id") && has) {
            if (cli_parse_int(a, argv[++i], 0, 100000, &first_id)) return 1;
        } else if (!strcmp(a, "--tag-size") && has) {
            if (cli_parse_double(a, argv[++i], &tag)) return 1;
        } else if (!strcmp(a, "--spacing") && has) {
            if (cli_parse_double(a, argv[++i], &spacing)) return 1;
        } else if (!strcmp(a, "--margin") && has) {
            if (cli_parse_double(a, argv[++i], &margin)) return 1;
        } else if (!strcmp(a, "--square") && has) {
            if (cli_parse_double(a, argv[++i], &square)) return 1;
        } else if (!strcmp(a, "--dpi") && has) {
            if (cli_parse_double(a, argv[++i], &dpi)) return 1;
        } else if (!strcmp(a, "--save") && has) {
            save = argv[++i];
        } else if (!strcmp(a, "--chessboard") && has) {
            const char *s = argv[++i];
            char tail;
            if (sscanf(s, "%ldx%ld%c", &ccols, &crows, &tail) != 2 || ccols < 2 || crows < 2)
                return cli_fail("board: --chessboard '%s': expected CxR inner corners, e.g. 9x6",
                                s);
            chess = 1;
        } else if (a[0] == '-' && a[1]) {
            return cli_fail("board: unknown or incomplete option '%s' (poise board --help)", a);
        } else if (!in) {
            in = a;
        } else {
            return cli_fail("board: more than one board file ('%s', '%s')", in, a);
        }
    }
    if (!out) return cli_fail("board: no output page: give -o PAGE.png");

    poise_board b;
    poise_error err;
    if (in) {
        if (poise_board_load(in, &b, &err)) return cli_fail_err(&err);
    } else if (chess) {
        if (poise_board_make_chessboard(&b, (int)ccols, (int)crows, square, &err))
            return cli_fail_err(&err);
    } else {
        if (spacing < 0) spacing = tag / 4;
        if (poise_board_make_grid(&b, family, (int)rows, (int)cols, tag, spacing, &err))
            return cli_fail_err(&err);
        b.first_id = (int)first_id;
    }
    if (margin >= 0) b.margin = margin;
    if (poise_board_validate(&b, &err)) return cli_fail_err(&err);

    poise_image page;
    if (poise_board_render(&b, dpi, &page, &err)) return cli_fail_err(&err);
    int rc = poise_image_save_gray(out, &page, &err);
    poise_image_free(&page);
    if (rc) return cli_fail_err(&err);
    if (save && poise_board_save(save, &b, &err)) return cli_fail_err(&err);

    double w, h, ox, oy;
    poise_board_page_size(&b, &w, &h, &ox, &oy);
    if (b.type == POISE_BOARD_APRILTAG_GRID)
        printf("%s: %d x %d %s tags, ids %d..%d, tag %.1f mm, gap %.1f mm, page %.1f x %.1f mm "
               "at %g dpi\n",
               out, b.rows, b.cols, b.family, b.first_id, b.first_id + b.rows * b.cols - 1,
               b.tag_size * 1e3, b.tag_spacing * 1e3, w * 1e3, h * 1e3, dpi);
    else
        printf("%s: chessboard %d x %d inner corners, square %.1f mm, page %.1f x %.1f mm at %g "
               "dpi\n",
               out, b.cols, b.rows, b.square * 1e3, w * 1e3, h * 1e3, dpi);
    return 0;
}
