/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_nsga2.c - non-dominated sorting, crowding distance and the rank
 * score NEAT reads with [neat] selection = nsga2 (neat_select.h). Every
 * sort has a total order (ties by index), so the results are the same bits
 * whatever qsort's algorithm. */
#include <math.h>
#include <stdlib.h>

#include "neat_select.h"

int neat_nsga2_dominates(const double *a, const double *b, int m)
{
    int better = 0;
    for (int k = 0; k < m; k++) {
        if (a[k] < b[k])
            return 0;
        if (a[k] > b[k])
            better = 1;
    }
    return better;
}

/* One objective of the points being sorted, for qsort (no context
 * argument in C11: the sort runs on (value, index) pairs instead). */
typedef struct Key {
    double v;
    int i;
} Key;

static int by_value(const void *x, const void *y)
{
    const Key *a = x, *b = y;
    if (a->v != b->v)
        return a->v < b->v ? -1 : 1;
    return (a->i > b->i) - (a->i < b->i);
}

/* Crowding distances of the front's points idx[0..nf): along each
 * objective sorted ascending, the ends +inf, the rest the normalised gap
 * between their neighbours; an objective constant over the front adds
 * nothing (no end is more extreme than another). */
static void crowding(const double *obj, int m, const int *idx, int nf, Key *key, double *crowd)
{
    for (int j = 0; j < nf; j++)
        crowd[idx[j]] = 0.0;
    for (int k = 0; k < m; k++) {
        for (int j = 0; j < nf; j++)
            key[j] = (Key){obj[(size_t)idx[j] * (size_t)m + (size_t)k], idx[j]};
        qsort(key, (size_t)nf, sizeof *key, by_value);
        double range = key[nf - 1].v - key[0].v;
        if (!(range > 0.0))
            continue;
        crowd[key[0].i] = INFINITY;
        crowd[key[nf - 1].i] = INFINITY;
        for (int j = 1; j < nf - 1; j++)
            crowd[key[j].i] += (key[j + 1].v - key[j - 1].v) / range;
    }
}

int neat_nsga2_rank(const double *obj, int n, int m, int *rank, double *crowd)
{
    if (n <= 0)
        return 0;
    /* Deb's fast non-dominated sort without the dominated lists (O(n)
     * memory): count who dominates each point, then peel front after
     * front, each member of a front lowering the counts of the points it
     * dominates. */
    int *count = malloc((size_t)n * sizeof *count);
    int *front = malloc((size_t)n * sizeof *front);
    Key *key = malloc((size_t)n * sizeof *key);
    if (!count || !front || !key) {
        free(count);
        free(front);
        free(key);
        return -1;
    }
    const size_t M = (size_t)m;
    for (int i = 0; i < n; i++) {
        count[i] = 0;
        for (int j = 0; j < n; j++)
            if (j != i && neat_nsga2_dominates(obj + (size_t)j * M, obj + (size_t)i * M, m))
                count[i]++;
    }
    int nf = 0;
    for (int i = 0; i < n; i++)
        if (count[i] == 0) {
            rank[i] = 0;
            front[nf++] = i;
        }
    /* front[start..end) is front r; the next one is appended after it */
    int start = 0, end = nf, r = 0;
    while (start < end) {
        crowding(obj, m, front + start, end - start, key, crowd);
        int next = end;
        for (int a = start; a < end; a++) {
            int p = front[a];
            for (int q = 0; q < n; q++)
                if (q != p && count[q] > 0 &&
                    neat_nsga2_dominates(obj + (size_t)p * M, obj + (size_t)q * M, m) &&
                    --count[q] == 0) {
                    rank[q] = r + 1;
                    front[next++] = q;
                }
        }
        start = end;
        end = next;
        r++;
    }
    free(count);
    free(front);
    free(key);
    return r;
}

/* The crowded-comparison order: front ascending, crowding descending,
 * then index (only to make the sort total; equals get equal scores). */
typedef struct Crowded {
    int rank;
    double crowd;
    int i;
} Crowded;

static int crowded_first(const void *x, const void *y)
{
    const Crowded *a = x, *b = y;
    if (a->rank != b->rank)
        return a->rank < b->rank ? -1 : 1;
    if (a->crowd != b->crowd)
        return a->crowd > b->crowd ? -1 : 1;
    return (a->i > b->i) - (a->i < b->i);
}

int neat_nsga2_score(const int *rank, const double *crowd, int n, double *score)
{
    if (n <= 0)
        return 0;
    Crowded *c = malloc((size_t)n * sizeof *c);
    if (!c)
        return -1;
    for (int i = 0; i < n; i++)
        c[i] = (Crowded){rank[i], crowd[i], i};
    qsort(c, (size_t)n, sizeof *c, crowded_first);
    for (int a = 0; a < n;) {
        int b = a; /* c[a..b) are equals: `a` points come before each of them */
        while (b < n && c[b].rank == c[a].rank && c[b].crowd == c[a].crowd)
            b++;
        for (int j = a; j < b; j++)
            score[c[j].i] = 1.0 - (double)a / (double)n;
        a = b;
    }
    free(c);
    return 0;
}
