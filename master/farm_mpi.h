/* SPDX-License-Identifier: GPL-3.0-or-later */
/* farm_mpi.h - the scheduler's transport over MPI (common/comm): a task
 * goes out as a farm_msg (generation + genome wire image) to rank
 * worker + 1; a result comes back as a wire_result image. Used by the
 * master and by `bench farm`, so both measure the same path.
 *
 * recv waits up to 20 ms (probe + poll_us sleeps) and reports "nothing";
 * an ERROR message from a worker fails with its line; other tags are
 * logged and dropped. Not collective. */
#ifndef MM_FARM_MPI_H
#define MM_FARM_MPI_H

#include <stddef.h>
#include <stdint.h>

#include "common/genome.h"
#include "master/sched.h"

/* Genome of task `task` (owned by the caller's population). */
typedef const Genome *(*FarmGenomeFn)(void *ctx, int task);

typedef struct FarmMpi {
    FarmGenomeFn genome;
    void *ctx;
    int32_t generation; /* stamped on every task sent */
    uint32_t kind;      /* FarmTaskKind (common/farm_msg.h), stamped likewise; 0: evaluate */
    long poll_us;
    uint8_t *buf; /* owned message buffer */
    size_t cap;
    double wait_s; /* seconds spent waiting for messages (accumulated) */
} FarmMpi;

/* The SchedOps that send and receive through f (which must outlive it). */
SchedOps farm_mpi_ops(FarmMpi *f);
/* Frees the buffer. Accepts NULL. */
void farm_mpi_release(FarmMpi *f);

#endif
