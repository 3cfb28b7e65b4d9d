/* SPDX-License-Identifier: GPL-3.0-or-later */
/* comm.h - the one module that calls MPI (no other file
 * calls MPI).
 *
 * Point-to-point messages are byte buffers with a tag. Sends never block:
 * comm_send copies the bytes and starts an MPI_Isend; the copy is released
 * once MPI reports the send complete (reaped inside comm_poll / comm_wait /
 * comm_flush). Receives are "probe, then receive exactly that message":
 * comm_poll / comm_wait report the source, tag and size of the next
 * message, comm_recv receives it into a buffer of that size.
 *
 * Waiting never busy-spins: comm_wait polls with MPI_Iprobe and sleeps
 * poll_us microseconds between probes, so an oversubscribed master or
 * worker leaves its core to the ranks doing work (docs/evolve.md, "The farm").
 *
 * Without an MPI launcher in the environment (no OMPI_COMM_WORLD_SIZE,
 * PMIX_RANK or PMI_SIZE) comm_init does not start MPI at all: the process
 * is rank 0 of 1 and every point-to-point call fails with ST_MPI. Set
 * MM_FORCE_MPI=1 to start MPI anyway (singleton init).
 *
 * Failure contract: functions returning int return 0 or ST_MPI / ST_NOMEM
 * / ST_INVALID with one line in st. Not thread-safe (one thread per rank). */
#ifndef MM_COMM_H
#define MM_COMM_H

#include <stddef.h>

#include "status.h"

/* Message tags of the master/worker protocol. */
enum CommTag {
    COMM_TAG_TASK = 1,   /* master -> worker: one genome to evaluate */
    COMM_TAG_RESULT = 2, /* worker -> master: one EvalResult */
    COMM_TAG_STOP = 3,   /* master -> worker: leave the loop (empty) */
    COMM_TAG_ERROR = 4,  /* worker -> master: one line of text, the worker stops */
    COMM_TAG_USER = 16   /* first tag free for benchmarks and tests */
};

/* Collective over all ranks: starts MPI (when launched under mpirun or
 * srun) and records rank and size. Calling it twice is a no-op. */
int comm_init(int *argc, char ***argv, Status *st);
/* Collective: waits for pending sends, then MPI_Finalize. Safe to call
 * when comm_init did not start MPI, and twice. Cannot fail (errors are
 * logged). */
void comm_finalize(void);
/* Not collective: MPI_Abort(COMM_WORLD, code) when MPI is running (the
 * last resort after an unrecoverable error on one rank); returns when MPI
 * is not running. */
void comm_abort(int code);

/* This rank and the number of ranks (0 and 1 before comm_init or without
 * MPI). Cannot fail. */
int comm_rank(void);
int comm_size(void);
/* Nonzero when MPI was started by comm_init. */
int comm_active(void);

/* Not collective. Starts sending buf[0..n) to rank dest with tag; returns
 * at once (buf may be reused). */
int comm_send(int dest, int tag, const void *buf, size_t n, Status *st);

/* Not collective. Looks for one incoming message from any rank with any
 * tag; *got = 1 and *src, *tag, *n set when one is there, *got = 0
 * otherwise. Also reaps completed sends. Never blocks. */
int comm_poll(int *got, int *src, int *tag, size_t *n, Status *st);

/* Not collective. Like comm_poll but waits (probe + nanosleep(poll_us))
 * until a message is there or timeout_us microseconds have passed
 * (timeout_us < 0: forever). *got says which. */
int comm_wait(long timeout_us, long poll_us, int *got, int *src, int *tag, size_t *n,
              Status *st);

/* Not collective. Receives the message that comm_poll/comm_wait just
 * reported (same src and tag) into buf, which holds n bytes. */
int comm_recv(int src, int tag, void *buf, size_t n, Status *st);

/* Not collective. Waits until every started send has completed. */
int comm_flush(Status *st);

/* Monotonic clock in seconds (for timings only; never in results). */
double comm_now(void);
/* Sleeps about us microseconds. */
void comm_sleep_us(long us);

#endif
