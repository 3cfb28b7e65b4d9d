/* SPDX-License-Identifier: GPL-3.0-or-later */
/* comm.c - every MPI call of the program lives here (see comm.h). */
#include "comm.h"

#include "clock.h"

#include <limits.h>
#include <mpi.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "log.h"

typedef struct PendingSend {
    MPI_Request req;
    void *buf;
} PendingSend;

static struct {
    int active;   /* MPI started by us */
    int finished; /* comm_finalize done */
    int rank, size;
    PendingSend *pend;
    int n_pend, cap_pend;
} g_comm = {0, 0, 0, 1, NULL, 0, 0};

static int mpi_fail(Status *st, int rc, const char *what)
{
    char text[MPI_MAX_ERROR_STRING] = "";
    int len = 0;
    MPI_Error_string(rc, text, &len);
    return st_fail(st, ST_MPI, "MPI: %s failed on rank %d: %s", what, g_comm.rank, text);
}

static int launched_by_mpi(void)
{
    static const char *vars[] = {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK",
                                 "MM_FORCE_MPI"};
    for (size_t i = 0; i < sizeof vars / sizeof vars[0]; i++)
        if (getenv(vars[i]) && getenv(vars[i])[0])
            return 1;
    return 0;
}

int comm_init(int *argc, char ***argv, Status *st)
{
    if (g_comm.active || !launched_by_mpi())
        return 0;
    int rc = MPI_Init(argc, argv);
    if (rc != MPI_SUCCESS)
        return st_fail(st, ST_MPI, "MPI: MPI_Init failed (code %d)", rc);
    /* Errors come back as codes so each one gets its line and a clean stop. */
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
    MPI_Comm_rank(MPI_COMM_WORLD, &g_comm.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_comm.size);
    g_comm.active = 1;
    log_set_rank(g_comm.rank, g_comm.size);
    return 0;
}

static void reap(int wait_all)
{
    int keep = 0;
    for (int i = 0; i < g_comm.n_pend; i++) {
        PendingSend *p = &g_comm.pend[i];
        int done = 0;
        if (wait_all) {
            MPI_Wait(&p->req, MPI_STATUS_IGNORE);
            done = 1;
        } else if (MPI_Test(&p->req, &done, MPI_STATUS_IGNORE) != MPI_SUCCESS) {
            done = 1; /* a failed request is reported by the receiver's side */
        }
        if (done)
            free(p->buf);
        else
            g_comm.pend[keep++] = *p;
    }
    g_comm.n_pend = keep;
}

void comm_finalize(void)
{
    if (!g_comm.active || g_comm.finished)
        return;
    reap(1);
    free(g_comm.pend);
    g_comm.pend = NULL;
    g_comm.cap_pend = 0;
    MPI_Finalize();
    g_comm.finished = 1;
    g_comm.active = 0;
}

void comm_abort(int code)
{
    if (g_comm.active)
        MPI_Abort(MPI_COMM_WORLD, code);
}

int comm_rank(void) { return g_comm.rank; }
int comm_size(void) { return g_comm.size; }
int comm_active(void) { return g_comm.active; }

static int need_mpi(Status *st)
{
    if (!g_comm.active)
        return st_fail(st, ST_MPI, "MPI: not running (start the job with mpirun or srun)");
    return 0;
}

int comm_send(int dest, int tag, const void *buf, size_t n, Status *st)
{
    if (need_mpi(st))
        return ST_MPI;
    if (n > (size_t)INT_MAX)
        return st_fail(st, ST_INVALID, "MPI: message of %zu bytes to rank %d is over the %d-byte limit",
                       n, dest, INT_MAX);
    if (g_comm.n_pend == g_comm.cap_pend) {
        reap(0);
        if (g_comm.n_pend == g_comm.cap_pend) {
            int cap = g_comm.cap_pend ? 2 * g_comm.cap_pend : 64;
            PendingSend *p = realloc(g_comm.pend, (size_t)cap * sizeof *p);
            if (!p)
                return st_fail(st, ST_NOMEM, "MPI: out of memory for a send queue of %d", cap);
            g_comm.pend = p;
            g_comm.cap_pend = cap;
        }
    }
    void *copy = malloc(n ? n : 1);
    if (!copy)
        return st_fail(st, ST_NOMEM, "MPI: out of memory for a %zu-byte message", n);
    if (n)
        memcpy(copy, buf, n);
    PendingSend *p = &g_comm.pend[g_comm.n_pend];
    int rc = MPI_Isend(copy, (int)n, MPI_BYTE, dest, tag, MPI_COMM_WORLD, &p->req);
    if (rc != MPI_SUCCESS) {
        free(copy);
        return mpi_fail(st, rc, "MPI_Isend");
    }
    p->buf = copy;
    g_comm.n_pend++;
    return 0;
}

int comm_poll(int *got, int *src, int *tag, size_t *n, Status *st)
{
    *got = 0;
    if (need_mpi(st))
        return ST_MPI;
    if (g_comm.n_pend)
        reap(0);
    int flag = 0;
    MPI_Status ms;
    int rc = MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &ms);
    if (rc != MPI_SUCCESS)
        return mpi_fail(st, rc, "MPI_Iprobe");
    if (!flag)
        return 0;
    int count = 0;
    rc = MPI_Get_count(&ms, MPI_BYTE, &count);
    if (rc != MPI_SUCCESS || count < 0)
        return mpi_fail(st, rc, "MPI_Get_count");
    *got = 1;
    *src = ms.MPI_SOURCE;
    *tag = ms.MPI_TAG;
    *n = (size_t)count;
    return 0;
}

double comm_now(void) { return clock_wall_s(); }

void comm_sleep_us(long us)
{
    if (us <= 0)
        return;
    struct timespec ts = {us / 1000000, (us % 1000000) * 1000};
    while (nanosleep(&ts, &ts) != 0) {
    }
}

int comm_wait(long timeout_us, long poll_us, int *got, int *src, int *tag, size_t *n, Status *st)
{
    double t_end = timeout_us < 0 ? 0.0 : comm_now() + 1e-6 * (double)timeout_us;
    for (;;) {
        int rc = comm_poll(got, src, tag, n, st);
        if (rc || *got)
            return rc;
        if (timeout_us >= 0 && comm_now() >= t_end)
            return 0;
        comm_sleep_us(poll_us > 0 ? poll_us : 1);
    }
}

int comm_recv(int src, int tag, void *buf, size_t n, Status *st)
{
    if (need_mpi(st))
        return ST_MPI;
    if (n > (size_t)INT_MAX)
        return st_fail(st, ST_INVALID, "MPI: message of %zu bytes from rank %d is over the limit", n,
                       src);
    unsigned char dummy;
    int rc = MPI_Recv(n ? buf : &dummy, (int)n, MPI_BYTE, src, tag, MPI_COMM_WORLD,
                      MPI_STATUS_IGNORE);
    if (rc != MPI_SUCCESS)
        return mpi_fail(st, rc, "MPI_Recv");
    return 0;
}

int comm_flush(Status *st)
{
    if (need_mpi(st))
        return ST_MPI;
    reap(1);
    return 0;
}
