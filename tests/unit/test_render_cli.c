/* `poise render` end to end: a canonical clip (written with poise_canonical_bvh_write) is
 * drawn as a still, a contact sheet, a comparison and a video; the outputs have the
 * expected sizes and frame counts, and failures (foreign rig, bad range, bad output) exit non-zero
 * with one "poise: error:" line and leave an existing output untouched. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "poise/canonical_bvh.h"
#include "poise/image.h"
#include "poise/video.h"

static const char *bin, *tmp;

/* Runs `poise render ARGS`, stderr to a file; returns the exit status. */
static int run(const char *args, char *errline, size_t n) {
    char cmd[12288];
    const char *errfile = check_path(tmp, "render_cli.err");
    snprintf(cmd, sizeof cmd, "'%s' render %s 2>'%s' >/dev/null", bin, args, errfile);
    int rc = system(cmd);
    if (errline) {
        errline[0] = 0;
        FILE *fp = fopen(errfile, "r");
        if (fp) {
            if (!fgets(errline, (int)n, fp)) errline[0] = 0;
            fclose(fp);
        }
    }
    return rc;
}

static void write_clip(const char *path, double reach) {
    poise_body body;
    poise_error err;
    poise_body_init(&body, 1.7, &err);
    poise_pose poses[12];
    for (int f = 0; f < 12; f++) {
        poise_pose_rest(&body, &poses[f]);
        poses[f].angle[POISE_DOF_SHOULDER_L_Z - 6] = reach * f / 11.0;
        poses[f].angle[POISE_DOF_CHEST_X - 6] = 0.2 * f / 11.0;
    }
    CHECK(poise_canonical_bvh_write(path, &body, poses, 12, 1.0 / 30, &err) == 0, "write: %s",
          err.message);
}

int main(void) {
    bin = check_env("POISE_BIN");
    tmp = check_env("POISE_TMP");
    char a[1024], b[1024], args[4096], line[1024];
    snprintf(a, sizeof a, "%s", check_path(tmp, "render_cli_a.bvh"));
    snprintf(b, sizeof b, "%s", check_path(tmp, "render_cli_b.bvh"));
    write_clip(a, 1.2);
    write_clip(b, -0.4);
    poise_image img = {0};
    poise_error err;

    char still[1024], foreign[1024]; /* check_path's buffers rotate: keep copies */
    snprintf(still, sizeof still, "%s", check_path(tmp, "render_cli_still.png"));
    snprintf(args, sizeof args, "'%s' -o '%s' --frames 11:11 --size 200x300", a, still);
    CHECK(run(args, line, sizeof line) == 0, "still failed: %s", line);
    CHECK(poise_image_load_gray(still, &img, &err) == 0, "%s", err.message);
    CHECK(img.width == 200 && img.height == 300, "still is %dx%d, expected 200x300", img.width,
          img.height);
    poise_image_free(&img);

    const char *sheet = check_path(tmp, "render_cli_sheet.png");
    snprintf(args, sizeof args, "'%s' -o '%s' --sheet 4 --compare '%s' --size 160x240", a, sheet,
             b);
    CHECK(run(args, line, sizeof line) == 0, "sheet failed: %s", line);
    CHECK(poise_image_load_gray(sheet, &img, &err) == 0, "%s", err.message);
    CHECK(img.width == 8 * 160 && img.height == 240, "sheet is %dx%d, expected %dx240", img.width,
          img.height, 8 * 160);
    poise_image_free(&img);

    const char *avi = check_path(tmp, "render_cli.avi");
    snprintf(args, sizeof args, "'%s' -o '%s' --frames 2:9 --compare '%s' --size 160x240", a, avi,
             b);
    CHECK(run(args, line, sizeof line) == 0, "video failed: %s", line);
    poise_video_reader *vr = NULL;
    CHECK(poise_video_reader_open(avi, &vr, &err) == 0, "%s", err.message);
    if (vr) {
        int frames = 0;
        while (poise_video_reader_read_gray(vr, &img, &err) == 1)
            frames++;
        check_note("video: %d frames %dx%d at %.1f fps", frames, poise_video_reader_width(vr),
                   poise_video_reader_height(vr), poise_video_reader_fps(vr));
        CHECK(frames == 8, "video has %d frames, expected 8", frames);
        CHECK(poise_video_reader_width(vr) == 320 && poise_video_reader_height(vr) == 240,
              "video size %dx%d", poise_video_reader_width(vr), poise_video_reader_height(vr));
        CHECK_NEAR(poise_video_reader_fps(vr), 30, 0.01, "video frame rate");
        poise_video_reader_close(vr);
        poise_image_free(&img);
    }

    /* Failures: one line, non-zero, existing output untouched. */
    snprintf(foreign, sizeof foreign, "%s", check_path(tmp, "render_cli_foreign.bvh"));
    FILE *fp = fopen(foreign, "w");
    fprintf(fp, "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition "
                "Zposition Zrotation Xrotation Yrotation\n JOINT Spine\n {\n  OFFSET 0 10 0\n  "
                "CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 10 0\n  "
                "}\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.033333\n0 90 0 0 0 0 0 0 0\n");
    fclose(fp);
    FILE *keep = fopen(still, "rb");
    fseek(keep, 0, SEEK_END);
    long still_size = ftell(keep);
    fclose(keep);
    struct {
        const char *args, *phrase;
    } bad[] = {
        {"'%s' -o '%s'", "canonical"},
        {"'%s' -o '%s' --frames 5:50", "--frames"},
        {"'%s' -o '%s' --sheet 0", "--sheet"},
        {"'%s' -o '%s' --camera 10,95,3", "elevation"},
        {"'%s' -o '%s' --bogus 1", "unknown option"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        snprintf(args, sizeof args, bad[i].args, i == 0 ? foreign : a, still);
        int rc = run(args, line, sizeof line);
        CHECK(rc != 0, "case %zu: expected failure", i);
        CHECK(strncmp(line, "poise: error: ", 14) == 0 && strstr(line, bad[i].phrase),
              "case %zu: message '%s' should be 'poise: error: ...%s...'", i, line, bad[i].phrase);
        line[strcspn(line, "\n")] = 0;
        check_note("failure %zu -> %s", i, line);
    }
    keep = fopen(still, "rb");
    fseek(keep, 0, SEEK_END);
    CHECK(ftell(keep) == still_size, "a failed run changed the existing output");
    fclose(keep);
    snprintf(args, sizeof args, "'%s' -o '%s/x.jpg'", a, tmp);
    CHECK(run(args, line, sizeof line) != 0 && strstr(line, ".png or .avi"), "bad extension: %s",
          line);
    snprintf(args, sizeof args, "--help");
    CHECK(run(args, NULL, 0) == 0, "--help must exit 0");
    return check_done();
}
