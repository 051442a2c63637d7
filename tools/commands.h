/* The poise subcommands: one file each (tools/cmd_<name>.c). Each takes argc/argv
 * with argv[0] = the command name, returns the process exit code, and reports
 * failure with cli_fail (one line "poise: error: ..." on stderr). */
#ifndef POISE_TOOLS_COMMANDS_H
#define POISE_TOOLS_COMMANDS_H

typedef int (*poise_command_fn)(int argc, char **argv);

typedef struct poise_command {
    const char *name;
    poise_command_fn run;
    const char *summary; /* one line for `poise --help` */
} poise_command;

/* The command table (tools/poise.c). */
extern const poise_command poise_commands[];

int cmd_info(int argc, char **argv);
int cmd_convert(int argc, char **argv);
int cmd_board(int argc, char **argv);
int cmd_track(int argc, char **argv);
int cmd_calibrate(int argc, char **argv);
int cmd_synth(int argc, char **argv);
int cmd_pose(int argc, char **argv);
int cmd_sets(int argc, char **argv);
int cmd_render(int argc, char **argv);

int cmd_restyle(int argc, char **argv);
int cmd_fit(int argc, char **argv);
int cmd_eval(int argc, char **argv);

#endif
