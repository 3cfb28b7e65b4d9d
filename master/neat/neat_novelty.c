/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_novelty.c - novelty search's sparseness and archive
 * (neat_select.h; Lehman & Stanley 2011). Brute-force k nearest
 * neighbours: a generation of n behaviours against an archive of a costs
 * n (n + a) distances, ~10^6 for n = 300 and a few thousand archived,
 * well under a millisecond's worth of a generation's evaluations. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "neat_select.h"

void neat_novelty_init(NeatNovelty *nv, int dim, double threshold)
{
    memset(nv, 0, sizeof *nv);
    nv->dim = dim;
    nv->threshold = threshold;
}

void neat_novelty_free(NeatNovelty *nv)
{
    free(nv->point);
    free(nv->genome_id);
    free(nv->generation);
    int dim = nv->dim;
    double t = nv->threshold;
    neat_novelty_init(nv, dim, t);
}

int neat_novelty_reserve(NeatNovelty *nv, int n)
{
    if (n <= nv->cap)
        return 0;
    int cap = nv->cap ? 2 * nv->cap : 64;
    while (cap < n)
        cap *= 2;
    double *p = realloc(nv->point, (size_t)cap * (size_t)(nv->dim > 0 ? nv->dim : 1) * sizeof *p);
    if (p)
        nv->point = p;
    int64_t *id = realloc(nv->genome_id, (size_t)cap * sizeof *id);
    if (id)
        nv->genome_id = id;
    int64_t *gen = realloc(nv->generation, (size_t)cap * sizeof *gen);
    if (gen)
        nv->generation = gen;
    if (!p || !id || !gen)
        return -1;
    nv->cap = cap;
    return 0;
}

static double distance(const double *a, const double *b, int dim)
{
    double s = 0.0;
    for (int d = 0; d < dim; d++) {
        double e = a[d] - b[d];
        s += e * e;
    }
    return sqrt(s);
}

/* Keeps the k smallest distances seen, ascending, in near[0..*m). */
static void keep_nearest(double *near, int *m, int k, double d)
{
    if (*m == k && !(d < near[k - 1]))
        return;
    int j = *m < k ? (*m)++ : k - 1;
    while (j > 0 && near[j - 1] > d) {
        near[j] = near[j - 1];
        j--;
    }
    near[j] = d;
}

int neat_novelty_score(const NeatNovelty *nv, const double *beh, const unsigned char *valid, int n,
                       int k, double *score)
{
    if (k < 1)
        k = 1;
    double *near = malloc((size_t)k * sizeof *near);
    if (!near)
        return -1;
    const int dim = nv->dim;
    for (int i = 0; i < n; i++) {
        score[i] = 0.0;
        if (!valid[i])
            continue;
        const double *x = beh + (size_t)i * (size_t)dim;
        int m = 0;
        for (int j = 0; j < n; j++)
            if (j != i && valid[j])
                keep_nearest(near, &m, k, distance(x, beh + (size_t)j * (size_t)dim, dim));
        for (int a = 0; a < nv->n; a++)
            keep_nearest(near, &m, k, distance(x, nv->point + (size_t)a * (size_t)dim, dim));
        double sum = 0.0;
        for (int j = 0; j < m; j++) /* ascending: the same bits whatever the visiting order */
            sum += near[j];
        score[i] = m > 0 ? sum / m : 0.0;
    }
    free(near);
    return 0;
}

int neat_novelty_update(NeatNovelty *nv, const double *beh, const unsigned char *valid,
                        const double *score, const int64_t *ids, int64_t generation, int n,
                        int stall_generations, int add_max)
{
    int cand = 0;
    for (int i = 0; i < n; i++)
        cand += valid[i] && score[i] > nv->threshold;
    if (neat_novelty_reserve(nv, nv->n + cand) < 0)
        return -1;
    const size_t dim = (size_t)nv->dim;
    const int first = nv->n;
    for (int i = 0; i < n; i++) {
        if (!valid[i] || !(score[i] > nv->threshold))
            continue;
        /* the whole generation was scored before any of it joined (L&S's
           steady-state NEAT archived one at a time): a behaviour within
           the threshold of one this generation already archived is not
           archived again (a champion's copy, bodies that all stood still) */
        const double *x = beh + (size_t)i * dim;
        int near = 0;
        for (int a = first; a < nv->n && !near; a++)
            near = !(distance(x, nv->point + (size_t)a * dim, nv->dim) > nv->threshold);
        if (near)
            continue;
        memcpy(nv->point + (size_t)nv->n * dim, x, dim * sizeof *nv->point);
        nv->genome_id[nv->n] = ids[i];
        nv->generation[nv->n] = generation;
        nv->n++;
    }
    int add = nv->n - first;
    nv->stall = add > 0 ? 0 : nv->stall + 1;
    if (add > add_max)
        nv->threshold *= NEAT_NOVELTY_RAISE;
    else if (stall_generations > 0 && nv->stall >= stall_generations) {
        nv->threshold *= NEAT_NOVELTY_LOWER;
        nv->stall = 0;
    }
    return 0;
}
