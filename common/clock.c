/* SPDX-License-Identifier: GPL-3.0-or-later */
/* clock.c - clocks in seconds (clock.h). */
#include "common/clock.h"

#include <time.h>

static double read_clock(clockid_t id)
{
    struct timespec t;
    clock_gettime(id, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

double clock_thread_cpu_s(void) { return read_clock(CLOCK_THREAD_CPUTIME_ID); }
double clock_process_cpu_s(void) { return read_clock(CLOCK_PROCESS_CPUTIME_ID); }
double clock_wall_s(void) { return read_clock(CLOCK_MONOTONIC); }
