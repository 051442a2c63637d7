/* The video and image codecs (video_cv.cpp, image_cv.cpp, track_cv.cpp) are
 * a module, poise_media.so, loaded on the first call that needs one. OpenCV's
 * videoio and imgcodecs bring ~240 shared libraries (FFmpeg, GStreamer,
 * GDCM, ...): linked into the program, loading them took 0.18 s of every
 * command's start (poise --version; 72 % of it in the dynamic loader), fit
 * and restyle included, which decode nothing. This file forwards the public
 * functions of poise/image.h, poise/video.h and track_decode.h to the module.
 *
 * Where the module is looked for, first found wins:
 *   $POISE_MEDIA_MODULE (a path; then nothing else is tried),
 *   DIR/../lib/poise_media.so for the running program's directory DIR (the
 *   build's tools/, tests/ and bench/ sit beside its lib/),
 *   the path the build wrote it to (POISE_MEDIA_MODULE_BUILT). */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "poise/image.h"
#include "poise/video.h"
#include "track_decode.h"

#define POISE_MEDIA_NAME "poise_media.so"

/* The module's entry points: the same names and signatures as the headers'
 * (X(return type, name, parameters)); the forwarding functions below are
 * written out, as their checks differ. */
#define MEDIA_FUNCTIONS(X)                                                                         \
    X(int, poise_image_load_gray, (const char *, poise_image *, poise_error *))                    \
    X(int, poise_image_save_gray, (const char *, const poise_image *, poise_error *))              \
    X(int, poise_image_save_rgb, (const char *, int, int, int, const uint8_t *, poise_error *))    \
    X(int, poise_video_writer_open,                                                                \
      (const char *, int, int, double, int, poise_video_writer **, poise_error *))                 \
    X(int, poise_video_writer_write_gray,                                                          \
      (poise_video_writer *, const poise_image *, poise_error *))                                  \
    X(int, poise_video_writer_write_rgb,                                                           \
      (poise_video_writer *, const uint8_t *, int, poise_error *))                                 \
    X(int, poise_video_writer_close, (poise_video_writer *, poise_error *))                        \
    X(void, poise_video_writer_abort, (poise_video_writer *))                                      \
    X(int, poise_video_reader_open, (const char *, poise_video_reader **, poise_error *))          \
    X(int, poise_video_reader_width, (const poise_video_reader *))                                 \
    X(int, poise_video_reader_height, (const poise_video_reader *))                                \
    X(double, poise_video_reader_fps, (const poise_video_reader *))                                \
    X(int, poise_video_reader_frame_count, (const poise_video_reader *))                           \
    X(int, poise_video_reader_read_gray, (poise_video_reader *, poise_image *, poise_error *))     \
    X(void, poise_video_reader_close, (poise_video_reader *))                                      \
    X(int, track_mjpg_open, (const char *, track_mjpg_reader **, poise_error *))                   \
    X(int, track_mjpg_read_gray, (track_mjpg_reader *, poise_image *, poise_error *))              \
    X(void, track_mjpg_close, (track_mjpg_reader *))

/* The table agrees with the headers, or the build stops. */
#define MEDIA_CHECK(ret, name, params)                                                             \
    _Static_assert(_Generic(&name, ret(*) params : 1, default : 0),                                \
                   #name " differs from its header");
MEDIA_FUNCTIONS(MEDIA_CHECK)
#undef MEDIA_CHECK

static struct {
#define MEDIA_POINTER(ret, name, params) ret(*name) params;
    MEDIA_FUNCTIONS(MEDIA_POINTER)
#undef MEDIA_POINTER
} media;
static int media_loaded;
static char media_error[1024];
static pthread_once_t media_once = PTHREAD_ONCE_INIT;

static char media_path[4200]; /* the module opened */

static void *open_module(const char *path, char *tried, size_t size) {
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (h && snprintf(media_path, sizeof media_path, "%s", path) < 0) media_path[0] = 0;
    if (!h) {
        const char *why = dlerror();
        size_t used = strlen(tried);
        /* Cut short if it must: the reasons are for the error message. */
        if (snprintf(tried + used, size - used, "%s%s", used ? "; " : "", why ? why : path) < 0)
            tried[used] = 0;
    }
    return h;
}

static void load_media(void) {
    char tried[sizeof media_error] = "";
    void *h = NULL;
    const char *env = getenv("POISE_MEDIA_MODULE");
    if (env && *env) {
        h = open_module(env, tried, sizeof tried);
    } else {
        char exe[4096];
        ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
        char *slash = n > 0 ? (exe[n] = 0, strrchr(exe, '/')) : NULL;
        if (slash) {
            char path[sizeof exe + 32];
            *slash = 0;
            snprintf(path, sizeof path, "%s/../lib/poise_media.so", exe);
            h = open_module(path, tried, sizeof tried);
        }
#ifdef POISE_MEDIA_MODULE_BUILT
        if (!h) h = open_module(POISE_MEDIA_MODULE_BUILT, tried, sizeof tried);
#endif
    }
    if (!h) {
        memcpy(media_error, tried, sizeof media_error);
        return;
    }
#define MEDIA_RESOLVE(ret, name, params)                                                           \
    if (!(*(void **)&media.name = dlsym(h, #name))) {                                              \
        if (snprintf(media_error, sizeof media_error, "%s lacks %s", media_path, #name) < 0)       \
            media_error[0] = 0;                                                                    \
        dlclose(h); /* a module from another build: nothing of it is used */                       \
        memset(&media, 0, sizeof media);                                                           \
        return;                                                                                    \
    }
    MEDIA_FUNCTIONS(MEDIA_RESOLVE)
#undef MEDIA_RESOLVE
    media_loaded = 1;
}

/* 1 once the module is loaded; 0 with err set (may be NULL) when it cannot be. */
static int media_ready(poise_error *err) {
    pthread_once(&media_once, load_media);
    if (media_loaded) return 1;
    const char *env = getenv("POISE_MEDIA_MODULE");
    poise_error_set(err, "cannot load the video and image codecs (%s): %s%s", POISE_MEDIA_NAME,
                    media_error, env && *env ? "" : "; set POISE_MEDIA_MODULE to its path");
    return 0;
}

/* Functions that take a poise_error fail with it when the module cannot be
 * loaded; the others take a handle only the module can have made, so it is
 * loaded by then (a NULL handle is ignored, as the module itself does). */
int poise_image_load_gray(const char *path, poise_image *img, poise_error *err) {
    memset(img, 0, sizeof *img);
    return media_ready(err) ? media.poise_image_load_gray(path, img, err) : -1;
}
int poise_image_save_gray(const char *path, const poise_image *img, poise_error *err) {
    return media_ready(err) ? media.poise_image_save_gray(path, img, err) : -1;
}
int poise_image_save_rgb(const char *path, int width, int height, int stride, const uint8_t *rgb,
                         poise_error *err) {
    return media_ready(err) ? media.poise_image_save_rgb(path, width, height, stride, rgb, err)
                            : -1;
}
int poise_video_writer_open(const char *path, int width, int height, double fps, int quality,
                            poise_video_writer **out, poise_error *err) {
    *out = NULL;
    return media_ready(err)
               ? media.poise_video_writer_open(path, width, height, fps, quality, out, err)
               : -1;
}
int poise_video_writer_write_gray(poise_video_writer *w, const poise_image *frame,
                                  poise_error *err) {
    return media_ready(err) ? media.poise_video_writer_write_gray(w, frame, err) : -1;
}
int poise_video_writer_write_rgb(poise_video_writer *w, const uint8_t *rgb, int stride,
                                 poise_error *err) {
    return media_ready(err) ? media.poise_video_writer_write_rgb(w, rgb, stride, err) : -1;
}
int poise_video_writer_close(poise_video_writer *w, poise_error *err) {
    return media_ready(err) ? media.poise_video_writer_close(w, err) : -1;
}
void poise_video_writer_abort(poise_video_writer *w) {
    if (w && media_ready(NULL)) media.poise_video_writer_abort(w);
}
int poise_video_reader_open(const char *path, poise_video_reader **out, poise_error *err) {
    *out = NULL;
    return media_ready(err) ? media.poise_video_reader_open(path, out, err) : -1;
}
int poise_video_reader_width(const poise_video_reader *r) {
    return media.poise_video_reader_width(r);
}
int poise_video_reader_height(const poise_video_reader *r) {
    return media.poise_video_reader_height(r);
}
double poise_video_reader_fps(const poise_video_reader *r) {
    return media.poise_video_reader_fps(r);
}
int poise_video_reader_frame_count(const poise_video_reader *r) {
    return media.poise_video_reader_frame_count(r);
}
int poise_video_reader_read_gray(poise_video_reader *r, poise_image *frame, poise_error *err) {
    return media.poise_video_reader_read_gray(r, frame, err);
}
void poise_video_reader_close(poise_video_reader *r) {
    if (r && media_ready(NULL)) media.poise_video_reader_close(r);
}
int track_mjpg_open(const char *path, track_mjpg_reader **out, poise_error *err) {
    *out = NULL;
    return media_ready(err) ? media.track_mjpg_open(path, out, err) : -1;
}
int track_mjpg_read_gray(track_mjpg_reader *r, poise_image *frame, poise_error *err) {
    return media.track_mjpg_read_gray(r, frame, err);
}
void track_mjpg_close(track_mjpg_reader *r) {
    if (r && media_ready(NULL)) media.track_mjpg_close(r);
}
