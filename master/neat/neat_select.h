/* neat_select.h - the scores [neat] selection gives NEAT in place of the
 * evaluation's fitness (neat.h NeatSelection): each a pure function of the
 * generation's results, so a run stays a pure function of (config, seed).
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

#endif
