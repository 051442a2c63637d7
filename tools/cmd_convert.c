/* Placeholder until the rig-map work lands (being written now). */
#include "cli.h"
#include "commands.h"
int cmd_convert(int argc, char **argv) {
    (void)argc, (void)argv;
    return cli_fail("convert: not built yet");
}
