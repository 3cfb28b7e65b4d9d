/* SPDX-License-Identifier: GPL-3.0-or-later */
/* farm_msg.h - the task message of the master/worker protocol: one
 * genome, the generation it belongs to and what to do with it (its kind).
 *
 * Layout: u32 generation, u32 kind (little-endian), then the genome's wire
 * image (common/wire.h). Results travel as wire_result images; STOP is an
 * empty message; ERROR is one line of text (common/comm.h tags).
 *
 * Kinds: FARM_TASK_EVAL (0) is the generation's evaluation. Another kind
 * (a re-score of the champion under other [sim] settings, say) is one
 * enum value here, the master stamping it on the tasks of its batch
 * (FarmMpi.kind, master/farm_mpi.h) and the worker's branch for it
 * (worker_loop.c, serve); a worker refuses a kind it does not serve with
 * one ERROR line. */
#ifndef MM_FARM_MSG_H
#define MM_FARM_MSG_H

#include <stddef.h>
#include <stdint.h>

#include "common/genome.h"
#include "common/status.h"

#define FARM_MSG_HEADER 8

typedef enum FarmTaskKind {
    FARM_TASK_EVAL = 0,       /* eval_genome under the run's config */
    FARM_TASK_STEP_GUARD = 1, /* the same at a quarter of the run's step ([sim] dt_scale x 1/4):
                                 the generation's champion, re-scored (master: the step guard) */
    FARM_TASK_N
} FarmTaskKind;

/* The step factor of FARM_TASK_STEP_GUARD. */
#define FARM_STEP_GUARD_FACTOR 0.25

/* Encodes (generation, kind, g) into *buf (grown with realloc as needed;
 * *cap its size), *len the message size. 0, ST_NOMEM or ST_INVALID (also
 * for a kind >= FARM_TASK_N). */
int farm_msg_task_encode(const Genome *g, int32_t generation, uint32_t kind, uint8_t **buf,
                         size_t *cap, size_t *len, Status *st);
/* Decodes a task message into *generation, *kind and g (replaced).
 * ST_FORMAT on a malformed message or an unknown kind (g unchanged). */
int farm_msg_task_decode(const uint8_t *buf, size_t len, int32_t *generation, uint32_t *kind,
                         Genome *g, Status *st);

#endif
