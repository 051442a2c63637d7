/* A minimal test harness: each CHECK prints a line only on failure (with file and
 * line), CHECK_NEAR prints the measured value; check_done() prints a summary and
 * returns the process exit code. Tests print the numbers they measured with
 * check_note so that ctest -V shows what was verified. */
#ifndef POISE_TEST_CHECK_H
#define POISE_TEST_CHECK_H

#include <math.h>
#include <stdio.h>

extern int check_failures;
extern int check_count;

#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        check_count++;                                                                             \
        if (!(cond)) {                                                                             \
            check_failures++;                                                                      \
            fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond);               \
            fprintf(stderr, __VA_ARGS__);                                                          \
            fputc('\n', stderr);                                                                   \
        }                                                                                          \
    } while (0)

/* |a - b| <= tol, NaN fails. */
#define CHECK_NEAR(a, b, tol, what)                                                                \
    do {                                                                                           \
        double check_a_ = (a), check_b_ = (b), check_t_ = (tol);                                   \
        check_count++;                                                                             \
        if (!(fabs(check_a_ - check_b_) <= check_t_)) {                                            \
            check_failures++;                                                                      \
            fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s: %.9g vs %.9g (tol %.3g)\n", __FILE__,   \
                    __LINE__, what, check_a_, check_b_, check_t_);                                 \
        }                                                                                          \
    } while (0)

/* Prints a measured figure: "note: <text>". */
void check_note(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* Prints "N passed, M failed" and returns 0 when nothing failed. */
int check_done(void);

/* Environment helpers: the directory (or die with a message). */
const char *check_env(const char *name);
/* Path join into a static rotating buffer: check_path(dir, "a/b.bvh"). */
const char *check_path(const char *dir, const char *rel);

/* Reference AprilTag detections (the .txt files of apriltag/test/data in
 * ../shared/data): one line per tag, "id, (x y), (x y), (x y), (x y)", corners in the
 * detector's order with (0,0) the top-left corner of the first pixel. */
#define CHECK_MAX_REF 64
typedef struct check_ref_tag {
    int id;
    double c[4][2];
} check_ref_tag;
/* Reads up to max lines of such a file; returns the count, or -1 if it cannot open. */
int check_read_tag_reference(const char *path, check_ref_tag *refs, int max);

#endif
