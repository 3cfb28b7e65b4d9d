/* SPDX-License-Identifier: GPL-3.0-or-later */
/* result.h - the fixed record one evaluation returns (README.md, "Outputs
 * and how to read them", decodes its flags for users).
 *
 * Workers fill it, it travels over MPI as bytes (common/wire encodes it),
 * the master applies it in genome order and stores it in checkpoints and
 * history. Plain data; no pointers. */
#ifndef MM_RESULT_H
#define MM_RESULT_H

#include <stdint.h>

/* Stages a life may have ([eval] stages; worker/evaluate's EVAL_MAX_STAGES):
 * the per-stage arrays below hold this many, the first n_stages used. */
#define RESULT_MAX_STAGES 8

/* flags: 0 means a clean evaluation. */
#define EVAL_FLAG_NONFINITE 1u     /* a simulation went non-finite: fitness 0 */
#define EVAL_FLAG_STRAIN 2u        /* strain beyond the bound: fitness 0 */
#define EVAL_FLAG_INVALID_LARVA 4u /* no soft body could be built (0-2 cells, collinear): d1 = 0 */
#define EVAL_FLAG_INVALID_ADULT 8u /* same for the adult: d2 = 0 */
#define EVAL_FLAG_CELL_LIMIT 16u   /* more than dev.max_cells_created cells made: fitness x penalty */
#define EVAL_FLAG_INVALID_STAGE 32u /* no body in a scored stage between the first and the last */

typedef struct EvalResult {
    int64_t genome_id;
    int32_t generation;
    uint32_t flags;
    double d1, d2;         /* distances of the first scored stage (larva) and the last (adult),
                              length units (a specialist: d2 = d1) */
    double fitness;        /* geometric mean of the scored stages' distances (sqrt(d1 d2) for
                              two), x penalty when over the cell limit, 0 when invalid */
    int32_t cells_larva;   /* live cells at the end of the first stage (step 600) */
    int32_t cells_adult;   /* live cells at the end of the last stage (step 1200) */
    int32_t cells_added;   /* cells created after the first stage (metamorphosis, 600-1200) */
    int32_t cells_removed; /* cells dead by apoptosis after the first stage */
    int32_t cells_created; /* cells ever created (including the first) */
    int32_t masses_larva, masses_adult; /* point masses in each soft body */
    double size_ratio;     /* cells_adult / cells_larva (0 if no larva) */
    double sim_seconds;    /* simulated locomotion time, both stages */
    double cpu_seconds;    /* wall time of the evaluation on its worker: never
                              written to checkpoints (they must not depend on
                              the clock), only to timings */
    /* per stage of the life, in order (stage k of [eval] stages; 0 beyond n_stages) */
    int32_t n_stages;                             /* stages of the life, 1..RESULT_MAX_STAGES */
    double stage_distance[RESULT_MAX_STAGES];     /* L: its distance (0: a grow stage, no body,
                                                     a flagged run) */
    int32_t stage_cells[RESULT_MAX_STAGES];       /* live cells at the end of its development */
    int32_t stage_added[RESULT_MAX_STAGES];       /* cells created during its development (stage
                                                     1: besides the first cell) */
    int32_t stage_removed[RESULT_MAX_STAGES];     /* cells dead by apoptosis during it */
    int32_t stage_masses[RESULT_MAX_STAGES];      /* point masses of its soft body */
    uint32_t stage_flags[RESULT_MAX_STAGES];      /* EVAL_FLAG_* of its body and scene */
    /* L: its body's centre-of-mass displacement after the warm-up in its first run (the
       un-nudged one); 0 with no body or a flagged run: [neat] selection = novelty's behaviour */
    double stage_dx[RESULT_MAX_STAGES], stage_dy[RESULT_MAX_STAGES];
    /* the closest self-contact of its first run over [sim] collide_radius (1: none; near 0: a
       node reached an edge of its own body); 1 with no body. `eval`'s diagnostic of the
       collision model: it neither travels over MPI nor goes into files (wire.c) */
    double stage_contact_gap[RESULT_MAX_STAGES];
} EvalResult;

#endif
