/* bench_util.h - helpers the benchmarks share: thread CPU time (other
 * processes on a busy machine inflate it far less than wall time) and a
 * qsort comparator for doubles. */
#ifndef MM_BENCH_UTIL_H
#define MM_BENCH_UTIL_H

/* CPU seconds used by the calling thread (CLOCK_THREAD_CPUTIME_ID). */
double bench_cpu_seconds(void);

/* qsort comparator: ascending doubles. */
int bench_cmp_double(const void *a, const void *b);

#endif
