/* poise: the command-line program. Dispatches to one file per subcommand. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "commands.h"

const poise_command poise_commands[] = {
    {"info", cmd_info, "what a BVH clip holds: joints, frames, unit, height, rig map"},
    {"convert", cmd_convert, "re-export a BVH clip (units, frame range), keeping its rig"},
    {"board", cmd_board, "print an AprilTag grid (or chessboard) calibration board as PNG"},
    {"track", cmd_track, "AprilTag tracks (CSV) from rig videos or still images"},
    {"synth", cmd_synth, "render a synthetic capture (videos + ground truth) from a scene file"},
    {"pose", cmd_pose, "solve one expressive pose (shape set, balance, reach, gaze) as BVH"},
    {"sets", cmd_sets, "list the shape sets: intensity range, what each drives, switches"},
    {"render", cmd_render,
     "preview a canonical clip: shaded figure, COM, support polygon (PNG/AVI)"},
    {"calibrate", cmd_calibrate, "camera intrinsics, extrinsics and floor frame from board videos"},
    {"restyle", cmd_restyle,
     "restyle a clip: shape sets, balance shifts, reach and gaze over time"},
    {"fit", cmd_fit, "fit the canonical body to a recorded clip (any rig) or to tag tracks"},
    {"eval", cmd_eval, "compare a fitted canonical clip with the truth (MPJPE, angles)"},
    {NULL, NULL, NULL},
};

static void usage(FILE *out) {
    fprintf(out, "usage: poise <command> [options]   (poise <command> --help for details)\n\n"
                 "Poise turns captured motion into expressive motion.\n\ncommands:\n");
    for (const poise_command *c = poise_commands; c->name; c++)
        fprintf(out, "  %-10s %s\n", c->name, c->summary);
}

int main(int argc, char **argv) {
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (cli_is_help(argv[1]) || !strcmp(argv[1], "help")) {
        usage(stdout);
        return 0;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("poise 0.1.0\n");
        return 0;
    }
    for (const poise_command *c = poise_commands; c->name; c++)
        if (!strcmp(c->name, argv[1])) return c->run(argc - 1, argv + 1);
    return cli_fail("unknown command '%s' (poise --help lists them)", argv[1]);
}
