/* SPDX-License-Identifier: GPL-3.0-or-later */
/* stats.h - the small order statistics the benchmarks, the evaluator's
 * repeated runs and the renderer share. */
#ifndef MM_STATS_H
#define MM_STATS_H

/* qsort comparator: ascending doubles (NaN compares equal to everything:
 * callers pass finite values). */
int stats_cmp_double(const void *a, const void *b);
/* Median of v[0..n) (sorts v in place; the mean of the two middle values
 * for even n); NaN for n <= 0. */
double stats_median(double *v, int n);
/* Smallest of v[0..n); +inf for n <= 0. */
double stats_min(const double *v, int n);

#endif
