/* bench_util.h - helpers the benchmarks share: thread CPU time (other
 * processes on a busy machine inflate it far less than wall time) and a
 * qsort comparator for doubles. */
#ifndef MM_BENCH_UTIL_H
#define MM_BENCH_UTIL_H

#include "worker/sim/sim.h"

/* CPU seconds used by the calling thread (CLOCK_THREAD_CPUTIME_ID). */
double bench_cpu_seconds(void);

/* qsort comparator: ascending doubles. */
int bench_cmp_double(const void *a, const void *b);

/* The [sim] parameters: defaults plus every --set. Returns 0, or the exit
 * status (2 for a bad --set) after printing the one-line reason. */
int bench_sim_params(SimParams *out);

#endif
