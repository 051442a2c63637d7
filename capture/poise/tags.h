/* AprilTag detection: a thin wrapper over the AprilTag 3 library that returns
 * corners in poise's pixel convention.
 *
 * Pixel convention (the track file's, DESIGN.md): OpenCV pixel centres, i.e.
 * (0, 0) is the CENTRE of the top-left pixel and (-0.5, -0.5) its top-left corner.
 * The AprilTag 3.3 library reports (0, 0) at the top-left CORNER of the first
 * pixel (measured in tests/unit/test_deps_apriltag.c), so every coordinate here is
 * the library's minus 0.5.
 *
 * Corner order: AprilTag's. For a tag seen upright (as printed), corners[0..3] are
 * bottom-left, bottom-right, top-right, top-left of the black square; in the tag
 * frame (x right, y down, z into the tag, origin at the centre, side s) they are
 * (-s/2, +s/2), (+s/2, +s/2), (+s/2, -s/2), (-s/2, -s/2).
 *
 * Threads: a poise_tag_detector is NOT safe to use from two threads at once; make
 * one per worker thread (each owns its own family tables, a few MB for tag36h11). */
#ifndef POISE_TAGS_H
#define POISE_TAGS_H

#include <stddef.h>

#include "poise/error.h"
#include "poise/image.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Detector options. Fill with poise_tag_options_default, then change fields. */
typedef struct poise_tag_options {
    /* Tag family by name: "tag36h11" (default), "tag25h9", "tag16h5", "tag36h10",
     * "tagStandard41h12", "tagStandard52h13", "tagCircle21h7", "tagCircle49h12",
     * "tagCustom48h12". The string is copied at detector creation. */
    const char *family;
    /* Quad detection runs on the image shrunk by this factor (>= 1). 2 (default)
     * is ~3x faster than 1 and loses only tags under ~25 px; corners are still
     * refined at full resolution when refine_edges is on. */
    double decimate;
    /* Gaussian blur (sigma, pixels) before quad detection; 0 (default) = none.
     * 0.8 helps on very noisy images. */
    double sigma;
    /* Sharpening of the decoded bit samples (default 0.25). Helps small tags. */
    double sharpening;
    /* 1 (default): snap quad edges to strong gradients at full resolution -- the
     * corner accuracy you want with decimate > 1. 0: corners from the quad fit. */
    int refine_edges;
    /* Threads inside one detection (default 1). With 2 cores, parallel frames
     * (poise_track) help far more than this. */
    int threads;
    /* Detections with more corrected bits than this are dropped (0..2, default
     * 2). tag16h5 is prone to false positives: use 0 or 1 there. */
    int max_hamming;
    /* Detections with a decision margin below this are dropped (default 0). */
    double min_margin;
    /* Small, noisy tags (docs/tracking.md has the measurements):
     * the searched region is enlarged this many times (bilinear, 1..4; default
     * 1 = off) before detection, so that tags one or two pixels a code cell
     * still segment into quads; corners are mapped back to the frame. */
    int upsample;
    /* AprilTag's quad thresholding (apriltag_detector_t.qtp), library defaults:
     * min_white_black_diff 5 (grey levels a threshold tile must span),
     * min_cluster_pixels 5, max_line_fit_mse 10 (px^2), deglitch 0. */
    int min_white_black_diff;
    int min_cluster_pixels;
    double max_line_fit_mse;
    int deglitch;
} poise_tag_options;

/* One detected tag. */
typedef struct poise_tag_detection {
    int id;
    int hamming;          /* corrected bit errors (0 = exact code) */
    double margin;        /* decision margin: mean |bit intensity - threshold| */
    double corners[4][2]; /* pixels, OpenCV pixel centres, AprilTag corner order */
    double centre[2];     /* projected tag centre, same convention */
} poise_tag_detection;

/* A growable list of detections (owned; free with poise_tag_list_free). */
typedef struct poise_tag_list {
    poise_tag_detection *items;
    size_t count, capacity;
} poise_tag_list;

typedef struct poise_tag_detector poise_tag_detector;

void poise_tag_options_default(poise_tag_options *opts);

/* Names of the supported families, NULL-terminated (static storage). */
const char *const *poise_tag_family_names(void);

/* Creates a detector. Fails (err names the option) on an unknown family or an
 * option out of range. *out is NULL on failure. */
int poise_tag_detector_create(const poise_tag_options *opts, poise_tag_detector **out,
                              poise_error *err);
void poise_tag_detector_free(poise_tag_detector *det);

/* Detects tags in a whole image and APPENDS them to list (list->count grows).
 * Fails only on out-of-memory or an invalid image (err says which). */
int poise_tag_detect(poise_tag_detector *det, const poise_image *img, poise_tag_list *list,
                     poise_error *err);

/* Same, in the rectangle [x0, x0+w) x [y0, y0+h) of img (clipped to the image);
 * corners are in the coordinates of the whole image. No pixel is copied unless
 * upsample > 1 (then the enlarged region goes to the detector's buffer). */
int poise_tag_detect_region(poise_tag_detector *det, const poise_image *img, int x0, int y0, int w,
                            int h, poise_tag_list *list, poise_error *err);

/* Appends one detection (copied). 0, or -1 when out of memory. */
int poise_tag_list_push(poise_tag_list *list, const poise_tag_detection *d);
void poise_tag_list_free(poise_tag_list *list);

/* The tag's bitmap as the library renders it (white border included, one pixel
 * per code cell: 10x10 for tag36h11, 8x8 for tag16h5), 0 = black, 255 = white;
 * *black_cells = width of the black square in cells (8 for tag36h11). Fails on an
 * unknown family or an id outside the family. */
int poise_tag_bitmap(const char *family, int id, poise_image *out, int *black_cells,
                     poise_error *err);

/* Number of codes in a family (587 for tag36h11), or -1 if unknown. */
int poise_tag_family_size(const char *family);

/* Cells across the rendered bitmap (10 for tag36h11) and across the black square
 * (8); the white border is (total - black) / 2 cells each side. 0, or -1 if the
 * family is unknown. */
int poise_tag_family_cells(const char *family, int *total_cells, int *black_cells);

/* Following a tag whose id is known (the tracker, between detections). */
typedef struct poise_tag_follow_options {
    /* Cells of the whole bitmap (10x10 for tag36h11, white ring included) whose
     * mean falls on the wrong side of the fitted black/white midpoint, at most
     * (default 4; two ids of tag36h11 differ in >= 11 cells in any rotation). */
    int max_mismatches;
    /* Fitted white - black difference, grey levels, at least (default 20). */
    double min_contrast;
    /* Translation search radius, px (0 = automatic: max(3, 0.4 x the tag side)). */
    double search_px;
    /* Blur of the camera (lens, pixel, compression) assumed by the template, px
     * (default 0.8). */
    double psf_px;
    /* Cells whose blurred template value is within this of mid-grey (0..0.5,
     * default 0.15) are not counted: they carry no evidence. At least half the
     * cells must count. */
    double grey_band;
} poise_tag_follow_options;

void poise_tag_follow_options_default(poise_tag_follow_options *opts);

/* Looks for the tag whose bitmap is `bits` (poise_tag_bitmap, black square
 * `black_cells` wide) near the predicted corners `guess` (pixels, OpenCV
 * pixel centres, AprilTag order): a translation search by normalised
 * cross-correlation on a blurred copy, then Gauss-Newton alignment of the
 * blurred bitmap (8 corner coordinates + gain and offset) coarse to fine, then a
 * cell-by-cell check. Returns 1 and fills *out (corners, centre; hamming = the
 * mismatched cells; margin = their mean distance from the midpoint, grey
 * levels) when the tag is verified there, 0 when not (or the guess is within a
 * few pixels of the image border), -1 when out of memory. */
int poise_tag_follow(const poise_image *img, const poise_image *bits, int black_cells,
                     const double guess[4][2], const poise_tag_follow_options *opts,
                     poise_tag_detection *out);

#ifdef __cplusplus
}
#endif
#endif
