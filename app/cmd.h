/* SPDX-License-Identifier: GPL-3.0-or-later */
/* cmd.h - the subcommands of `metamorph`, one file each (app/cmd_NAME.c),
 * dispatched by app/main.c. Only app/ includes this header. */
#ifndef MM_APP_CMD_H
#define MM_APP_CMD_H

/* Subcommands: int cmd_NAME(int argc, char **argv), argv[0] = the
 * subcommand's name. Return the process exit status (0 ok, 2 bad config
 * or usage, 99 checkpointed-not-finished, 1 other failure). */
typedef int (*AppCommand)(int argc, char **argv);

int cmd_config(int argc, char **argv);
int cmd_eval(int argc, char **argv);
int cmd_evolve(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_inspect(int argc, char **argv);
int cmd_export(int argc, char **argv);

#endif
