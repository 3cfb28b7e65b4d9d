/* SPDX-License-Identifier: GPL-3.0-or-later */
/* status.h - the one error type for everything that can fail from outside
 * (files, configs, checkpoints, MPI, command lines).
 *
 * A function that can fail takes a Status* last, returns 0 on success and
 * a nonzero StatusCode on failure, having written one human-readable line
 * into st->msg (no trailing newline): which file, which key or dataset,
 * what was expected, what was found. st may be NULL (message dropped). */
#ifndef MM_STATUS_H
#define MM_STATUS_H

enum StatusCode {
    ST_OK = 0,
    ST_IO = 1,      /* a file could not be opened, read, written, synced */
    ST_CONFIG = 2,  /* a config file or --set override is wrong */
    ST_FORMAT = 3,  /* a checkpoint / genome file / buffer is malformed */
    ST_MPI = 4,     /* an MPI call failed */
    ST_NOMEM = 5,   /* allocation failed */
    ST_USAGE = 6,   /* a command-line flag is wrong */
    ST_INVALID = 7, /* a value is outside what the operation accepts */
    ST_REFUSED = 8  /* a start was refused (other config, other format) */
};

typedef struct Status {
    int code;
    char msg[1024];
} Status;

/* Clears st (code ST_OK, empty message). Accepts NULL. */
void st_clear(Status *st);

/* Records a failure: st->code = code, st->msg = printf(fmt, ...).
 * Returns code so callers can `return st_fail(st, ST_IO, "...")`.
 * Accepts st == NULL. Cannot fail. */
int st_fail(Status *st, int code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Short name of a code ("io", "config", ...). Cannot fail. */
const char *st_code_name(int code);

#endif
