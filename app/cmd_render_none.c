/* SPDX-License-Identifier: GPL-3.0-or-later */
/* cmd_render_none.c - `metamorph render` in a build without pictures
 * (`make NO_RENDER=1`, or no cairo found): the Makefile builds this file
 * instead of app/cmd_render.c and leaves the render layer out, so nothing
 * else changes. Every other subcommand works as in a full build. */
#include <stdio.h>

#include "app/cmd.h"

int cmd_render(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fputs("metamorph: render: this build has no pictures (built with NO_RENDER=1 or without cairo); "
          "evolve, eval, inspect, export and config work as usual: rebuild with cairo for pictures\n",
          stderr);
    return 1;
}
