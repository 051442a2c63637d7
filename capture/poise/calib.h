/* Camera calibration from board views: intrinsics (pinhole + OpenCV's five
 * distortion terms), multi-camera extrinsics refined jointly, and the world frame
 * from a board lying on the floor.
 *
 * Pipeline (poise_calib_rig):
 * 1. Intrinsics per camera with cv::calibrateCamera on up to max_views views spread
 *    over the sequence. Views whose RMS is above max(bad_view_factor x median,
 *    bad_view_px) are flagged bad and the calibration is repeated without them.
 * 2. Board pose in every view of every camera (cv::solvePnP, iterative, from the
 *    planar IPPE start); views reprojecting worse than the bad-view threshold are
 *    flagged and not used below.
 * 3. Extrinsics: relative poses between cameras from frames where the board is seen
 *    by both (median of the per-frame estimates; cameras linked through others when
 *    they never share a frame with camera 0), then a joint Levenberg-Marquardt
 *    refinement of all camera poses and all board poses over every corner of every
 *    good view (intrinsics held fixed; Schur complement on the board poses).
 * 4. World frame: the board pose at floor_frame (the board lying face up on the
 *    floor): origin at opts->floor_origin on the board, axes as poise_board_floor_rotation: board
 * +x -> world +X, printed face normal -> world +Y (up), board +y -> world +Z. Without a floor frame
 * the world is camera 0's frame.
 *
 * Pixels: OpenCV pixel-centre convention throughout (poise/camera.h).
 * This header hides OpenCV (capture/calib_cv.cpp) and pure C (capture/calib.c). */
#ifndef POISE_CALIB_H
#define POISE_CALIB_H

#include "poise/board.h"
#include "poise/camera.h"
#include "poise/error.h"
#include "poise/image.h"
#include "poise/rig.h"
#include "poise/tracks.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One view: board points and where they were seen in one image of one camera. */
typedef struct poise_calib_view {
    int frame; /* frame (video) or image index */
    int npoints;
    poise_vec3 *object;  /* board frame, metres (owned) */
    double (*pixels)[2]; /* OpenCV pixel centres (owned) */
} poise_calib_view;

void poise_calib_view_free(poise_calib_view *v);

/* Fills a view from the track rows of (camera, frame) whose tag ids lie on the
 * grid board: 4 points per tag. Tags with a corner less than border_px from the
 * edge of a width x height image (or outside it) are left out: the detector found
 * them from edges the image cuts off (on studio4's sweeps such corners were 1-7 px
 * off, and those within 3 px of the edge 0.33 px RMS against 0.17 px inside).
 * width <= 0 keeps every tag. Returns 0 (npoints may be 0), -1 out of memory. */
#define POISE_CALIB_BORDER_PX 4.0 /* the border poise calibrate passes */
int poise_calib_view_from_tracks(const poise_board *board, const poise_track_row *rows,
                                 size_t nrows, int frame, int width, int height, double border_px,
                                 poise_calib_view *v, poise_error *err);

/* Chessboard corners in a grey image (cv::findChessboardCorners with the fast
 * check, then cornerSubPix 11x11): fills v (rows*cols points, row-major) and
 * returns 1 when found, 0 when not (v empty), -1 on error. */
int poise_calib_find_chessboard(const poise_board *board, const poise_image *img, int frame,
                                poise_calib_view *v, poise_error *err);

typedef struct poise_calib_options {
    int fix_k3;             /* hold k3 at 0 (few or weakly tilted views); default 0 */
    int fix_tangential;     /* hold p1 = p2 = 0; default 0 */
    int fix_aspect;         /* fx = fy; default 0 */
    int max_views;          /* views used for intrinsics, spread evenly (default 50) */
    int min_points;         /* views with fewer points are skipped (default 12) */
    double bad_view_px;     /* absolute bad-view floor, px RMS (default 1.0) */
    double bad_view_factor; /* relative bad-view threshold x median (default 3) */
    int floor_frame;        /* frame with the board on the floor, -1 = none */
    /* 1 (default): views of different cameras with the same frame number were taken
     * at the same instant (synchronised videos) and tie the cameras together. 0: only
     * the floor frame is shared (per-camera sweeps + one floor still per camera). */
    int synchronized;
    /* Board-frame point that becomes the world origin at the floor frame (default
     * (0,0,0), the board origin; poise calibrate passes the pattern's centre). */
    poise_vec3 floor_origin;
} poise_calib_options;

void poise_calib_options_default(poise_calib_options *o);

/* Per-view outcome. */
typedef struct poise_calib_view_report {
    int frame;
    int npoints;
    double rms_px;   /* reprojection RMS with the final model (NaN if no pose) */
    int used;        /* 1: used for intrinsics */
    int bad;         /* 1: flagged */
    char reason[96]; /* why it was flagged */
} poise_calib_view_report;

typedef struct poise_calib_camera_report {
    char name[POISE_CAMERA_NAME_MAX];
    double rms_px;            /* final RMS over this camera's good views (joint model) */
    double intrinsics_rms_px; /* cv::calibrateCamera's RMS */
    int views, views_used, views_bad;
    poise_calib_view_report *per_view; /* `views` entries, owned */
    double coverage;                   /* fraction of a 8x8 image grid touched by corners */
} poise_calib_camera_report;

typedef struct poise_calib_report {
    int ncameras;
    poise_calib_camera_report *cameras; /* owned */
    double rms_px;                      /* over all cameras after the joint refinement */
    int joint_iterations;
    int shared_frames; /* frames seen by >= 2 cameras (used for extrinsics) */
    int floor_frame;   /* -1 when the world is camera 0's frame */
    int floor_cameras; /* cameras that saw the floor frame */
    char warnings[8][160];
    int nwarnings;
} poise_calib_report;

void poise_calib_report_free(poise_calib_report *r);

/* Input for one camera: its views (any frames, ascending), name and image size. */
typedef struct poise_calib_input {
    const char *name;
    int width, height;
    const poise_calib_view *views;
    int nviews;
} poise_calib_input;

/* The whole pipeline above. fixed_intrinsics: NULL, or one camera per input whose
 * intrinsics are taken as given (only extrinsics are solved). On success *rig holds
 * the cameras (owned) and *report the figures. Fails, naming the camera, when a
 * camera has too few usable views (3 for intrinsics, 1 shared with the others for
 * extrinsics) or when the floor frame is seen by no camera. */
int poise_calib_rig(const poise_calib_input *inputs, int ncams,
                    const poise_camera *fixed_intrinsics, const poise_calib_options *opts,
                    poise_rig *rig, poise_calib_report *report, poise_error *err);

/* ---- Comparing a calibration with a known camera (calib_compare.c) ---- */

/* How far an estimated camera is from a reference one (e.g. synthetic truth). */
typedef struct poise_calib_comparison {
    double fx_rel, fy_rel; /* est / ref - 1 (0.003 = 0.3 %) */
    double principal_px;   /* distance between the principal points, px */
    /* Intrinsic model difference over the image: a 9 x 9 grid of pixels reaching the
     * image corners, each pixel's ray under the reference rotated by the best-fit small
     * rotation between the two camera frames (a principal-point shift and a camera
     * rotation are interchangeable; mrcal compares models the same way), then
     * projected with the estimate; worst and RMS distance to the pixel, px. */
    double model_worst_px, model_rms_px;
    double centre_m;     /* distance between the camera centres (world frame), metres */
    double rotation_deg; /* angle between the camera orientations, degrees */
} poise_calib_comparison;

/* Fills *out. Fails (err) when the image sizes differ or a grid pixel cannot be
 * undistorted or projected by one of the models. */
int poise_calib_compare(const poise_camera *ref, const poise_camera *est,
                        poise_calib_comparison *out, poise_error *err);

/* ---- OpenCV bridge (calib_cv.cpp) ---- */

/* cv::calibrateCamera on views (all used): fills cam's fx, fy, cx, cy, dist (size
 * from cam->width/height; R, t untouched) and per-view RMS (per_view_rms may be
 * NULL). Returns 0; -1 with err when OpenCV fails or views are degenerate. */
int poise_calib_intrinsics_cv(const poise_calib_view *const *views, int nviews,
                              const poise_calib_options *opts, poise_camera *cam, double *rms_px,
                              double *per_view_rms, poise_error *err);

/* Board pose in the camera frame from one view: x_cam = R x_board + t (cv::solvePnP:
 * IPPE for the start, then iterative refinement). rms_px may be NULL. */
int poise_calib_solve_pnp(const poise_camera *cam, const poise_vec3 *object,
                          const double (*pixels)[2], int n, poise_mat3 *R, poise_vec3 *t,
                          double *rms_px, poise_error *err);

#ifdef __cplusplus
}
#endif
#endif
