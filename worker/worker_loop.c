/* SPDX-License-Identifier: GPL-3.0-or-later */
/* worker_loop.c - see worker_loop.h. */
#include "worker_loop.h"

#include <signal.h>
#include <stdlib.h>
#include <string.h>

#include "common/comm.h"
#include "common/farm_msg.h"
#include "common/log.h"
#include "common/wire.h"

void worker_ignore_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = SIG_IGN;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGUSR1, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
}

static double now_s(void) { return comm_now(); }

int worker_loop(WorkerEvalFn fn, void *ctx, long poll_us, int64_t *n_done, Status *st)
{
    uint8_t *buf = NULL;
    size_t cap = 0;
    Genome g;
    genome_init(&g);
    int failed = 0, rc = 0;
    int64_t done = 0;
    Status es;
    for (;;) {
        int got = 0, src = -1, tag = 0;
        size_t n = 0;
        if ((rc = comm_wait(-1, poll_us, &got, &src, &tag, &n, st)))
            break; /* MPI itself failed: nothing more can be said to the master */
        if (n + 1 > cap) {
            uint8_t *b = realloc(buf, n + 1);
            if (!b) {
                rc = st_fail(st, ST_NOMEM, "worker: out of memory for a %zu-byte message", n);
                break;
            }
            buf = b;
            cap = n + 1;
        }
        if ((rc = comm_recv(src, tag, buf, n, st)))
            break;
        if (tag == COMM_TAG_STOP)
            break;
        if (tag != COMM_TAG_TASK || failed)
            continue;
        st_clear(&es);
        int32_t gen = 0;
        uint32_t kind = 0;
        EvalResult res;
        memset(&res, 0, sizeof res);
        int erc = farm_msg_task_decode(buf, n, &gen, &kind, &g, &es);
        /* serve: every FarmTaskKind goes to fn, which knows what each means
           (farm_msg_task_decode refuses kinds >= FARM_TASK_N) */
        if (!erc) {
            double t0 = now_s();
            erc = fn(ctx, kind, &g, gen, &res, &es);
            if (res.cpu_seconds <= 0)
                res.cpu_seconds = now_s() - t0;
        }
        if (erc) {
            /* Report once, then drain until STOP. */
            failed = erc;
            st_fail(st, erc, "%s", es.msg);
            comm_send(0, COMM_TAG_ERROR, es.msg, strlen(es.msg), &es);
            continue;
        }
        res.genome_id = g.id;
        res.generation = gen;
        uint8_t img[WIRE_RESULT_MAX];
        wire_result_encode(&res, img);
        if ((rc = comm_send(0, COMM_TAG_RESULT, img, wire_result_size(), st)))
            break;
        done++;
    }
    Status fs;
    comm_flush(&fs);
    genome_free(&g);
    free(buf);
    if (n_done)
        *n_done = done;
    return rc ? rc : failed;
}
