/* Track files: AprilTag detections over time, one CSV row per detection
 * (DESIGN.md, "Conventions"):
 *
 *   # poise tracks v1
 *   # pixels: OpenCV pixel-centre convention, (0,0) = centre of the top-left pixel
 *   # corners: AprilTag order (upright tag: bottom-left, bottom-right, top-right, top-left)
 *   # family: tag36h11
 *   # cameras: 2 (cam0 cam1)
 *   # frames: 300
 *   # fps: 30
 *   frame,camera,tag_id,x0,y0,x1,y1,x2,y2,x3,y3,margin
 *   0,0,12,403.512,220.250,...,87.3
 *
 * frame: 0-based frame index in the video (or image index for stills); camera:
 * 0-based index in the rig's camera order; margin: the detector's decision margin.
 * Lines starting with '#' are comments; "# key: value" comments before the header
 * are metadata (family, cameras, frames, fps), all optional on reading. Extra columns
 * after margin (named in the header, e.g. a truth file's "visible") are ignored. Rows are sorted
 * by (frame, camera, tag_id) when written. */
#ifndef POISE_TRACKS_H
#define POISE_TRACKS_H

#include <stddef.h>

#include "poise/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define POISE_TRACKS_MAX_CAMERAS 64

typedef struct poise_track_row {
    int frame, camera, tag_id;
    double corners[4][2]; /* pixels, OpenCV pixel centres, AprilTag order */
    double margin;
} poise_track_row;

/* The frame rates a track file, the tracker and the fit accept, frames per
 * second (a '# fps:' outside them is an error; a video reporting one is taken
 * as unknown). */
#define POISE_FPS_MIN 0.1
#define POISE_FPS_MAX 1000.0

/* A set of detections plus metadata. Owns rows and names. Zero-initialise. */
typedef struct poise_tracks {
    poise_track_row *rows;
    size_t count, capacity;
    char family[32]; /* "" = unknown */
    int ncameras;    /* 0 = unknown (reader: 1 + the largest camera index seen) */
    int nframes;     /* 0 = unknown (reader: 1 + the largest frame seen) */
    double fps;      /* frames per second of the videos; 0 = unknown (stills) */
    char *camera_names[POISE_TRACKS_MAX_CAMERAS]; /* optional, owned (NULL = unnamed) */
} poise_tracks;

/* Appends a row (copied). 0, or -1 (err set) when out of memory. */
int poise_tracks_push(poise_tracks *t, const poise_track_row *row, poise_error *err);

/* Sorts rows by (frame, camera, tag_id). */
void poise_tracks_sort(poise_tracks *t);

/* Reads a track file. On failure err names the file and the line ("tracks.csv:17:
 * expected 12 fields, found 9") and *t is left empty. Non-finite numbers, negative
 * frame/camera indices and a missing or wrong header are errors. */
int poise_tracks_load(const char *path, poise_tracks *t, poise_error *err);

/* The same from `size` bytes of text in memory (not NUL-terminated; not modified);
 * `source` names it in errors the way the path does. */
int poise_tracks_parse(const char *text, size_t size, const char *source, poise_tracks *t,
                       poise_error *err);

/* Writes (sorted copy; t is not modified) atomically: the file appears complete
 * or not at all. Coordinates with 3 decimals (1/1000 px), margin with 2. */
int poise_tracks_save(const char *path, const poise_tracks *t, poise_error *err);

/* Sets camera i's name (copied). */
int poise_tracks_set_camera_name(poise_tracks *t, int i, const char *name, poise_error *err);

void poise_tracks_free(poise_tracks *t);

#ifdef __cplusplus
}
#endif
#endif
