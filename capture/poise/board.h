/* Calibration boards: an AprilTag grid (JSON file) or a classic chessboard.
 *
 * AprilTag grid board file (all lengths in metres):
 *
 *   {"type": "apriltag_grid", "family": "tag36h11", "rows": 4, "cols": 6,
 *    "tag_size": 0.05, "tag_spacing": 0.0125, "first_id": 0, "margin": 0.0125}
 *
 * - tag_size: side of each tag's black square; tag_spacing: white gap between the
 *   black squares of neighbouring tags; margin (optional, default tag_spacing): white
 *   border outside the outermost black squares on the printed page; first_id
 *   (optional, default 0). Ids run row-major from the top-left tag as printed:
 *   id = first_id + r * cols + c.
 * - Board frame: origin at the top-left OUTER corner of the black square of tag
 *   (r=0, c=0); +x along the columns (right as printed), +y along the rows (down as
 *   printed), +z = x cross y, INTO the board (the printed face looks along -z).
 *   Tag (r, c) has its centre at (c (s+g) + s/2, r (s+g) + s/2, 0) and the board's
 *   axes (same as AprilTag's tag frame: x right, y down, z into the tag).
 *
 * Chessboard file: {"type": "chessboard", "cols": 9, "rows": 6, "square": 0.025}:
 * cols x rows INNER corners; corner (i, j) (column i, row j) is at (i S, j S, 0),
 * listed row-major (index j * cols + i), origin at the first inner corner.
 *
 * A board lying face up on the floor defines the world frame (DESIGN.md: Y up,
 * floor y = 0): board point (u, v, 0) -> world (u, 0, v); see
 * poise_board_floor_rotation. */
#ifndef POISE_BOARD_H
#define POISE_BOARD_H

#include "poise/error.h"
#include "poise/image.h"
#include "poise/math.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum poise_board_type {
    POISE_BOARD_APRILTAG_GRID = 0,
    POISE_BOARD_CHESSBOARD = 1
} poise_board_type;

typedef struct poise_board {
    poise_board_type type;
    char family[32];    /* grid: tag family name */
    int rows, cols;     /* grid: tags; chessboard: inner corners */
    double tag_size;    /* grid: black square side, m */
    double tag_spacing; /* grid: gap between black squares, m */
    double margin;      /* printed white border outside the pattern, m */
    int first_id;       /* grid: id of tag (0, 0) */
    double square;      /* chessboard: square side, m */
} poise_board;

/* Fills a grid board with defaults for the fields not given (margin = spacing,
 * first_id 0) and validates it. */
int poise_board_make_grid(poise_board *b, const char *family, int rows, int cols, double tag_size,
                          double tag_spacing, poise_error *err);
/* A chessboard of cols x rows inner corners with squares of `square` metres. */
int poise_board_make_chessboard(poise_board *b, int cols, int rows, double square,
                                poise_error *err);

/* Checks sizes (positive, finite), the family, ids inside the family, and that the
 * spacing leaves room for each tag's white border (tag36h11: spacing >= tag_size/4).
 * Messages name the field. */
int poise_board_validate(const poise_board *b, poise_error *err);

/* Reads a board file. Syntax errors give "<path>:<line>:<column>: ..."; unknown or
 * missing keys and bad values name the key. */
int poise_board_load(const char *path, poise_board *b, poise_error *err);
int poise_board_parse(const char *text, const char *source, poise_board *b, poise_error *err);
/* Writes a board file atomically. */
int poise_board_save(const char *path, const poise_board *b, poise_error *err);

/* Number of tags (grid) or 0 (chessboard). */
int poise_board_tag_count(const poise_board *b);
/* Number of 3-D points: 4 per tag (grid) or rows * cols (chessboard). */
int poise_board_point_count(const poise_board *b);

/* Grid: the four black-square corners of tag `id` in the board frame, AprilTag
 * order (see poise/tags.h). Returns 0, or -1 when id is not on this board. */
int poise_board_tag_corners(const poise_board *b, int id, poise_vec3 out[4]);
/* Grid: the tag's centre in the board frame; -1 when id is not on the board. */
int poise_board_tag_centre(const poise_board *b, int id, poise_vec3 *out);
/* Chessboard: inner corner k (row-major) in the board frame. */
poise_vec3 poise_board_chess_corner(const poise_board *b, int k);

/* Printed extent including the margin (metres), and the offset of the board frame's
 * origin from the page's top-left corner (metres, x right, y down). */
void poise_board_page_size(const poise_board *b, double *width, double *height, double *origin_x,
                           double *origin_y);

/* Renders the printable page at `dpi` dots per inch (8-bit grey, black 0, white 255).
 * Each pixel takes the colour at its centre (hard edges). Fails when the page would
 * exceed 20000 px on a side or a tag cell would be under 2 pixels. */
int poise_board_render(const poise_board *b, double dpi, poise_image *out, poise_error *err);

/* Rotation taking board-frame vectors to world vectors for a board lying face up
 * on the floor: (u, v, w) -> (u, -w, v). */
poise_mat3 poise_board_floor_rotation(void);

#ifdef __cplusplus
}
#endif
#endif
