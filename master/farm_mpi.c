/* SPDX-License-Identifier: GPL-3.0-or-later */
/* farm_mpi.c - see farm_mpi.h. */
#include "farm_mpi.h"

#include <stdlib.h>

#include "common/comm.h"
#include "common/farm_msg.h"
#include "common/log.h"
#include "common/wire.h"

static int f_send(void *ctx, int worker, int task, Status *st)
{
    FarmMpi *f = ctx;
    size_t len = 0;
    int rc = farm_msg_task_encode(f->genome(f->ctx, task), f->generation, f->kind, &f->buf, &f->cap, &len, st);
    return rc ? rc : comm_send(worker + 1, COMM_TAG_TASK, f->buf, len, st);
}

static int f_recv(void *ctx, int *worker, EvalResult *res, int *got, Status *st)
{
    FarmMpi *f = ctx;
    int src = -1, tag = 0;
    size_t n = 0;
    double t0 = comm_now();
    int rc = comm_wait(20000, f->poll_us, got, &src, &tag, &n, st);
    f->wait_s += comm_now() - t0;
    if (rc || !*got)
        return rc;
    *got = 0;
    if (n + 1 > f->cap) {
        uint8_t *b = realloc(f->buf, n + 1);
        if (!b)
            return st_fail(st, ST_NOMEM, "farm: out of memory for a %zu-byte message", n);
        f->buf = b;
        f->cap = n + 1;
    }
    if ((rc = comm_recv(src, tag, f->buf, n, st)))
        return rc;
    if (tag == COMM_TAG_ERROR) {
        f->buf[n] = 0;
        return st_fail(st, ST_INVALID, "worker rank %d: %s", src, (char *)f->buf);
    }
    if (tag != COMM_TAG_RESULT) {
        log_warn("farm: unexpected message (tag %d, %zu bytes) from rank %d dropped", tag, n, src);
        return 0;
    }
    if ((rc = wire_result_decode(res, f->buf, n, st)))
        return rc;
    *worker = src - 1;
    *got = 1;
    return 0;
}

SchedOps farm_mpi_ops(FarmMpi *f)
{
    SchedOps ops = {f, f_send, f_recv};
    return ops;
}

void farm_mpi_release(FarmMpi *f)
{
    if (!f)
        return;
    free(f->buf);
    f->buf = NULL;
    f->cap = 0;
}
