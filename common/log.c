/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "log.h"

#include <stdarg.h>
#include <stdio.h>

static int g_rank = -1;
static LogLevel g_level = LOG_INFO;

void log_set_rank(int rank, int size) { g_rank = size > 1 ? rank : -1; }
void log_set_level(LogLevel level) { g_level = level; }
LogLevel log_get_level(void) { return g_level; }

void log_msg(LogLevel level, const char *fmt, ...)
{
    static const char *names[] = {"error", "warn", "info", "debug"};
    if (level > g_level)
        return;
    char line[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    /* One fprintf per line so ranks sharing a terminal do not interleave
     * within a line. */
    if (g_rank >= 0)
        fprintf(stderr, "metamorph[%d]: %s: %s\n", g_rank, names[level], line);
    else
        fprintf(stderr, "metamorph: %s: %s\n", names[level], line);
}
