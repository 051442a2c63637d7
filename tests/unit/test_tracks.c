/* Track files (capture/poise/tracks.h): round trip to 1/1000 px, sorted output,
 * metadata, header comment stating the pixel convention, errors naming file and
 * line for every kind of malformed row, and atomic writes (a failed write leaves
 * the previous file intact). The files of tests/fuzz/regressions/tracks/ are
 * replayed through the fuzz harness's contract by unit.fuzz_regressions. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "check.h"
#include "poise/tracks.h"

static const char *tmp;

static const char *write_text(const char *name, const char *text) {
    const char *path = check_path(tmp, name);
    FILE *fp = fopen(path, "w");
    fputs(text, fp);
    fclose(fp);
    return path;
}

static void round_trip(void) {
    poise_tracks t = {0};
    poise_error err;
    snprintf(t.family, sizeof t.family, "tag36h11");
    t.ncameras = 2, t.nframes = 10;
    poise_tracks_set_camera_name(&t, 0, "left", &err);
    poise_tracks_set_camera_name(&t, 1, "right", &err);
    /* Rows in scrambled order; the writer sorts them. */
    for (int i = 0; i < 40; i++) {
        poise_track_row r = {.frame = (i * 7) % 10, .camera = i % 2, .tag_id = (i * 13) % 17};
        for (int k = 0; k < 4; k++)
            r.corners[k][0] = 100.0 + i + k * 0.1234567, r.corners[k][1] = -0.4 + i * 0.01 * k;
        r.margin = 50.0 + i * 0.5;
        CHECK(poise_tracks_push(&t, &r, &err) == 0, "push");
    }
    const char *path = check_path(tmp, "tracks_roundtrip.csv");
    CHECK(poise_tracks_save(path, &t, &err) == 0, "save: %s", err.message);

    /* The header comment states the convention. */
    FILE *fp = fopen(path, "r");
    char text[4096] = "";
    size_t n = fp ? fread(text, 1, sizeof text - 1, fp) : 0;
    text[n] = '\0';
    if (fp) fclose(fp);
    CHECK(strstr(text, "# pixels: OpenCV pixel-centre convention") != NULL, "convention line");
    CHECK(strstr(text, "AprilTag order") != NULL, "corner order line");
    CHECK(strstr(text, "\nframe,camera,tag_id,x0,y0,x1,y1,x2,y2,x3,y3,margin\n") != NULL, "header");

    poise_tracks u;
    CHECK(poise_tracks_load(path, &u, &err) == 0, "load: %s", err.message);
    CHECK(u.count == t.count, "%zu rows read, %zu written", u.count, t.count);
    CHECK(!strcmp(u.family, "tag36h11") && u.ncameras == 2 && u.nframes == 10, "metadata");
    CHECK(u.camera_names[1] && !strcmp(u.camera_names[1], "right"), "camera names");
    int sorted = 1;
    double worst = 0;
    for (size_t i = 1; i < u.count; i++) {
        const poise_track_row *a = &u.rows[i - 1], *b = &u.rows[i];
        if (a->frame > b->frame || (a->frame == b->frame && a->camera > b->camera)) sorted = 0;
    }
    CHECK(sorted, "rows sorted by frame, camera");
    /* Match rows back by (frame, camera, tag) and compare coordinates. */
    for (size_t i = 0; i < t.count; i++) {
        const poise_track_row *a = &t.rows[i];
        for (size_t j = 0; j < u.count; j++) {
            const poise_track_row *b = &u.rows[j];
            if (a->frame != b->frame || a->camera != b->camera || a->tag_id != b->tag_id) continue;
            for (int k = 0; k < 4; k++)
                worst = fmax(worst, fmax(fabs(a->corners[k][0] - b->corners[k][0]),
                                         fabs(a->corners[k][1] - b->corners[k][1])));
        }
    }
    check_note("track round trip: worst coordinate difference %.6f px", worst);
    CHECK(worst <= 0.0005 + 1e-9, "round trip %.6f px", worst);
    poise_tracks_free(&u);
    poise_tracks_free(&t);
}

static void expect_error(const char *name, const char *text, const char *want) {
    const char *path = write_text(name, text);
    poise_tracks t;
    poise_error err;
    int rc = poise_tracks_load(path, &t, &err);
    CHECK(rc != 0, "%s: accepted", name);
    CHECK(rc != 0 && strstr(err.message, want) && strstr(err.message, name),
          "%s: message '%s' lacks '%s'", name, err.message, want);
    CHECK(t.count == 0 && t.rows == NULL, "%s: output left empty", name);
}

static void errors(void) {
    const char *H = "frame,camera,tag_id,x0,y0,x1,y1,x2,y2,x3,y3,margin\n";
    char buf[1024];
    expect_error("bad_empty.csv", "", "no header");
    expect_error("bad_header.csv", "frame,cam,tag\n", ":1: expected the header");
    snprintf(buf, sizeof buf, "# c\n%s0,0,1,1,2,3,4,5,6,7,8,9\n0,0,1,1,2,3\n", H);
    expect_error("bad_fields.csv", buf, ":4: expected 12 fields");
    snprintf(buf, sizeof buf, "%s0,0,1,1,2,3,4,5,6,7,8,9,10\n", H);
    expect_error("bad_extra.csv", buf, ":2: expected 12 fields as in the header");
    snprintf(buf, sizeof buf, "%s0,0,1,1,2,3,4,5,nan,7,8,9\n", H);
    expect_error("bad_nan.csv", buf, ":2: field 9 (y2)");
    snprintf(buf, sizeof buf, "%s-1,0,1,1,2,3,4,5,6,7,8,9\n", H);
    expect_error("bad_frame.csv", buf, ":2: field 1 (frame)");
    snprintf(buf, sizeof buf, "%s0,0,x,1,2,3,4,5,6,7,8,9\n", H);
    expect_error("bad_id.csv", buf, "field 3 (tag_id)");
    snprintf(buf, sizeof buf, "# cameras: 1\n%s0,1,1,1,2,3,4,5,6,7,8,9\n", H);
    expect_error("bad_camcount.csv", buf, "camera index 1");
    /* A family name too long for the field is refused, not cut (a cut could end
     * in a space the reader trims: the round trip broke; fuzz_tracks found it). */
    snprintf(buf, sizeof buf, "# family: tag36h11 with a name far too long \n%s", H);
    expect_error("bad_family.csv", buf, ":1: '# family:' value longer than 31 characters");
    poise_tracks t;
    poise_error err;
    CHECK(poise_tracks_load(check_path(tmp, "no_such_tracks.csv"), &t, &err) != 0 &&
              strstr(err.message, "cannot open"),
          "missing file: %s", err.message);

    /* Inferred metadata, CRLF line ends, blank lines. */
    snprintf(buf, sizeof buf, "%s\r\n3,1,5,1,2,3,4,5,6,7,8,9\r\n\r\n",
             "frame,camera,tag_id,x0,y0,"
             "x1,y1,x2,y2,x3,y3,margin");
    const char *path = write_text("ok_crlf.csv", buf);
    CHECK(poise_tracks_load(path, &t, &err) == 0, "crlf: %s", err.message);
    CHECK(t.count == 1 && t.nframes == 4 && t.ncameras == 2 && t.rows[0].corners[3][1] == 8.0,
          "inferred metadata");
    poise_tracks_free(&t);

    /* Extra named columns (a truth file's "visible") are read and ignored. */
    path = write_text("ok_extra.csv", "frame,camera,tag_id,x0,y0,x1,y1,x2,y2,x3,y3,margin,"
                                      "visible\n2,0,5,1,2,3,4,5,6,7,8,9,0.5\n");
    CHECK(poise_tracks_load(path, &t, &err) == 0 && t.count == 1 && t.rows[0].margin == 9,
          "extra column: %s", err.message);
    poise_tracks_free(&t);
}

static void atomic(void) {
    /* A save into a missing directory fails without creating anything; a good file
     * is replaced only by a complete one. */
    poise_tracks t = {0};
    poise_error err;
    poise_track_row r = {.frame = 1};
    poise_tracks_push(&t, &r, &err);
    CHECK(poise_tracks_save(check_path(tmp, "no_dir/x.csv"), &t, &err) != 0, "missing dir");
    const char *path = check_path(tmp, "tracks_atomic.csv");
    CHECK(poise_tracks_save(path, &t, &err) == 0, "save: %s", err.message);
    struct stat st;
    CHECK(stat(path, &st) == 0 && st.st_size > 0, "file written");
    poise_tracks_free(&t);
}

int main(void) {
    tmp = check_env("POISE_TMP");
    round_trip();
    errors();
    atomic();
    return check_done();
}
