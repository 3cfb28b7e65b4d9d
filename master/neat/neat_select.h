/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_select.h - the scores [neat] selection gives NEAT in place of the
 * evaluation's fitness (neat.h NeatSelection): each a pure function of the
 * generation's results (and, for novelty, of an archive the caller keeps
 * and checkpoints), so a run stays a pure function of (config, seed).
 *
 * nsga2 (Deb, Pratap, Agarwal & Meyarivan 2002, "A fast and elitist
 * multiobjective genetic algorithm: NSGA-II"): points of m objectives,
 * larger is better (the stage distances). a dominates b when a_k >= b_k
 * for every k and a_k > b_k for one. Front 0 is the points nobody
 * dominates, front r + 1 those only points of fronts <= r dominate. The
 * crowding distance of a point is, over the objectives whose range in its
 * front is not 0, the sum of (f_k(next) - f_k(prev)) / (max_k - min_k)
 * between its neighbours along objective k; the front's ends along k get
 * +inf. NSGA-II's crowded comparison orders points by front, then by
 * crowding distance, larger first; NEAT gets score = 1 - (points strictly
 * before it in that order) / n, in (0, 1]: 1 for the best, equal for
 * equals. Not collective; cannot fail except out of memory. */
#ifndef MM_NEAT_SELECT_H
#define MM_NEAT_SELECT_H

#include <stdint.h>

/* Fronts and crowding distances of n points obj[i * m + k] (finite; m >=
 * 1): rank[i] = the front of point i (0: non-dominated), crowd[i] its
 * crowding distance within that front (+inf at an end). Returns the number
 * of fronts (0 when n = 0), or -1 out of memory. O(m n^2) time, O(n)
 * memory. */
int neat_nsga2_rank(const double *obj, int n, int m, int *rank, double *crowd);

/* The crowded-comparison score of each point from its front and crowding
 * distance (above): score[i] in (0, 1]. 0, or -1 out of memory. */
int neat_nsga2_score(const int *rank, const double *crowd, int n, double *score);

/* Does a dominate b (m objectives, larger is better)? */
int neat_nsga2_dominates(const double *a, const double *b, int m);

/* ---- novelty (Lehman & Stanley 2011, "Abandoning objectives: evolution
 * through the search for novelty alone") ---------------------------------
 * A behaviour is a point of dim numbers (metamorph: the centre-of-mass
 * displacement dx, dy of each stage, L). Its sparseness is the mean
 * Euclidean distance to its k nearest neighbours among the generation's
 * other valid behaviours and the archive (fewer when there are fewer; 0
 * with none); the k distances are summed in ascending order, so the bits
 * do not depend on the order points are visited in. After a generation
 * is scored, each valid behaviour whose sparseness exceeds the threshold
 * joins the archive (in genome order), unless it is within the threshold
 * of one that joined in the same generation (the generation is scored
 * before any of it joins: L&S's steady-state NEAT archived one
 * individual at a time); the threshold is then lowered to
 * NEAT_NOVELTY_LOWER x itself after novelty_stall generations in a row
 * without an addition, raised to NEAT_NOVELTY_RAISE x itself when more
 * than novelty_add_max joined in one generation (L&S's dynamic rho_min). */
#define NEAT_NOVELTY_LOWER 0.95
#define NEAT_NOVELTY_RAISE 1.2

typedef struct NeatNovelty {
    int dim;             /* numbers per behaviour */
    int n, cap;          /* archived behaviours */
    double *point;       /* [n * dim] */
    int64_t *genome_id;  /* [n] the genome that showed it */
    int64_t *generation; /* [n] the generation it was evaluated in */
    double threshold;    /* L: the current rho_min */
    int64_t stall;       /* generations in a row without an addition */
} NeatNovelty;

/* An empty archive for behaviours of dim numbers. Cannot fail. */
void neat_novelty_init(NeatNovelty *nv, int dim, double threshold);
/* Releases it (leaves it empty). Accepts an empty one. */
void neat_novelty_free(NeatNovelty *nv);
/* Room for n archived behaviours. 0, or -1 out of memory. */
int neat_novelty_reserve(NeatNovelty *nv, int n);

/* Sparseness of the n behaviours beh[i * nv->dim ..] (valid[i] == 0: not
 * a neighbour, score 0) into score[0..n). 0, or -1 out of memory. */
int neat_novelty_score(const NeatNovelty *nv, const double *beh, const unsigned char *valid, int n,
                       int k, double *score);
/* Archives the valid behaviours whose score exceeds the threshold (ids[i]
 * and generation recorded with them), then steps the threshold (above).
 * 0, or -1 out of memory (archive unchanged). */
int neat_novelty_update(NeatNovelty *nv, const double *beh, const unsigned char *valid,
                        const double *score, const int64_t *ids, int64_t generation, int n,
                        int stall_generations, int add_max);


#endif
