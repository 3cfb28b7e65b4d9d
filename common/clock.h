/* SPDX-License-Identifier: GPL-3.0-or-later */
/* clock.h - the clocks metamorph reads, in seconds as doubles: the
 * calling thread's CPU time (robust to a loaded machine: what evaluations
 * and benchmarks report), the process's CPU time, and monotonic wall
 * time. None may be used for anything a result depends on (docs/evolve.md,
 * "Determinism"): they feed timings only. Cannot fail. */
#ifndef MM_CLOCK_H
#define MM_CLOCK_H

double clock_thread_cpu_s(void); /* CLOCK_THREAD_CPUTIME_ID */
double clock_process_cpu_s(void); /* CLOCK_PROCESS_CPUTIME_ID */
double clock_wall_s(void);        /* CLOCK_MONOTONIC */

#endif
