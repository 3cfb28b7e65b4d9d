/* master.c - the evolution loop of rank 0 (see master.h). */
#include "master.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/ckpt.h"
#include "common/comm.h"
#include "common/log.h"
#include "master/farm_mpi.h"
#include "master/sched.h"

#define F(x) offsetof(FarmParams, x)
const CfgKey farm_cfg_keys[] = {
    {"queue_depth", CFG_INT, "tasks", "2", 1, 64, NULL, F(queue_depth), CFG_NOT_IDENTITY,
     "tasks a worker holds at once: one running, the rest queued ahead so it never waits for "
     "the master. paper: not stated (no farm); 2 = one queued ahead"},
    {"poll_us", CFG_INT, "us", "50", 1, 1e6, NULL, F(poll_us), CFG_NOT_IDENTITY,
     "sleep between message probes of an idle master or worker (no busy spinning on "
     "oversubscribed nodes). paper: not stated; 50 us: bench farm at 32 workers loses ~4 % "
     "to latency at 200 us, ~1-2 % at 50 us, for ~20k cheap probes/s on the master"},
};
#undef F
const int farm_cfg_n_keys = (int)(sizeof farm_cfg_keys / sizeof farm_cfg_keys[0]);

/* ---- stop requests --------------------------------------------------- */

static volatile sig_atomic_t g_stop;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

void master_install_signal_handlers(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGUSR1, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
}

void master_request_stop(void) { g_stop = 1; }
int master_stop_requested(void) { return g_stop != 0; }

/* ---- history ---------------------------------------------------------- */

enum { HI_GENERATION, HI_N_SPECIES, HI_LARVA, HI_ADULT, HI_ADDED, HI_REMOVED, HI_CREATED, HI_N };
static const char *const HI_NAMES[HI_N] = {"generation",       "n_species",        "best_cells_larva",
                                           "best_cells_adult", "best_cells_added", "best_cells_removed",
                                           "best_cells_created"};
enum { HD_BEST, HD_MEAN, HD_D1, HD_D2, HD_RATIO, HD_MEAN_ADDED, HD_MEAN_REMOVED, HD_MEAN_RATIO, HD_N };
static const char *const HD_NAMES[HD_N] = {"best_fitness",  "mean_fitness",     "best_d1",
                                           "best_d2",       "best_size_ratio",  "mean_cells_added",
                                           "mean_cells_removed", "mean_size_ratio"};

typedef struct History {
    int n, cap;
    int64_t *icol[HI_N];
    double *dcol[HD_N];
    Genome *champ; /* each generation's champion */
} History;

static void history_free(History *h)
{
    for (int c = 0; c < HI_N; c++)
        free(h->icol[c]);
    for (int c = 0; c < HD_N; c++)
        free(h->dcol[c]);
    for (int i = 0; i < h->n; i++)
        genome_free(&h->champ[i]);
    free(h->champ);
    memset(h, 0, sizeof *h);
}

static int history_reserve(History *h, int n, Status *st)
{
    if (n <= h->cap)
        return 0;
    int cap = h->cap ? h->cap : 64;
    while (cap < n)
        cap *= 2;
    for (int c = 0; c < HI_N; c++) {
        int64_t *p = realloc(h->icol[c], (size_t)cap * sizeof *p);
        if (!p)
            return st_fail(st, ST_NOMEM, "history: out of memory for %d rows", cap);
        h->icol[c] = p;
    }
    for (int c = 0; c < HD_N; c++) {
        double *p = realloc(h->dcol[c], (size_t)cap * sizeof *p);
        if (!p)
            return st_fail(st, ST_NOMEM, "history: out of memory for %d rows", cap);
        h->dcol[c] = p;
    }
    Genome *g = realloc(h->champ, (size_t)cap * sizeof *g);
    if (!g)
        return st_fail(st, ST_NOMEM, "history: out of memory for %d champions", cap);
    h->champ = g;
    h->cap = cap;
    return 0;
}

/* ---- per-genome result columns of /population ---------------------- */

enum { PI_FLAGS, PI_LARVA, PI_ADULT, PI_ADDED, PI_REMOVED, PI_CREATED, PI_N };
static const char *const PI_NAMES[PI_N] = {"flags",       "cells_larva",   "cells_adult",
                                           "cells_added", "cells_removed", "cells_created"};
enum { PD_FITNESS, PD_D1, PD_D2, PD_RATIO, PD_N };
static const char *const PD_NAMES[PD_N] = {"fitness", "d1", "d2", "size_ratio"};

static int64_t res_int(const EvalResult *r, int c)
{
    switch (c) {
    case PI_FLAGS: return r->flags;
    case PI_LARVA: return r->cells_larva;
    case PI_ADULT: return r->cells_adult;
    case PI_ADDED: return r->cells_added;
    case PI_REMOVED: return r->cells_removed;
    default: return r->cells_created;
    }
}

static void res_set_int(EvalResult *r, int c, int64_t v)
{
    int32_t x = (int32_t)v;
    switch (c) {
    case PI_FLAGS: r->flags = (uint32_t)v; break;
    case PI_LARVA: r->cells_larva = x; break;
    case PI_ADULT: r->cells_adult = x; break;
    case PI_ADDED: r->cells_added = x; break;
    case PI_REMOVED: r->cells_removed = x; break;
    default: r->cells_created = x; break;
    }
}

static double *res_dbl(EvalResult *r, int c)
{
    switch (c) {
    case PD_FITNESS: return &r->fitness;
    case PD_D1: return &r->d1;
    case PD_D2: return &r->d2;
    default: return &r->size_ratio;
    }
}

/* ---- the master's state ---------------------------------------------- */

typedef struct Master {
    const MasterRun *r;
    NeatPop *pop;
    int gen_done;    /* generations completed */
    int need_advance; /* the population is evaluated (res[] holds its results) */
    int n;            /* population size */
    EvalResult *res;
    History h;
    Genome champ;
    EvalResult champ_res;
    int64_t champ_gen;
    int have_champ;
    int n_workers;
    Sched *sched;
    uint8_t *buf;
    size_t cap;
    int64_t *ids;
    double *cost;
    /* last generation's cost per genome id (scheduling only) */
    int64_t *prev_id;
    double *prev_cpu;
    int n_prev;
    double prev_cpu_per_gene;
    int32_t cur_gen;
    int last_ckpt;
} Master;

static void master_free(Master *m)
{
    neat_pop_destroy(m->pop);
    free(m->res);
    history_free(&m->h);
    genome_free(&m->champ);
    sched_destroy(m->sched);
    free(m->buf);
    free(m->ids);
    free(m->cost);
    free(m->prev_id);
    free(m->prev_cpu);
}

static int alloc_pop_arrays(Master *m, Status *st)
{
    m->n = neat_pop_size(m->pop);
    m->res = calloc((size_t)m->n, sizeof *m->res);
    m->ids = calloc((size_t)m->n, sizeof *m->ids);
    m->cost = calloc((size_t)m->n, sizeof *m->cost);
    m->prev_id = calloc((size_t)m->n, sizeof *m->prev_id);
    m->prev_cpu = calloc((size_t)m->n, sizeof *m->prev_cpu);
    if (!m->res || !m->ids || !m->cost || !m->prev_id || !m->prev_cpu)
        return st_fail(st, ST_NOMEM, "master: out of memory for a population of %d", m->n);
    return 0;
}

/* ---- checkpoint: write -------------------------------------------- */

static int put_results(Bundle *b, const EvalResult *res, const int64_t *species, int n, Status *st)
{
    int64_t *iv = malloc((size_t)(n ? n : 1) * sizeof *iv);
    double *dv = malloc((size_t)(n ? n : 1) * sizeof *dv);
    int rc = 0;
    if (!iv || !dv)
        rc = st_fail(st, ST_NOMEM, "checkpoint: out of memory");
    for (int c = 0; c < PI_N && !rc; c++) {
        for (int i = 0; i < n; i++)
            iv[i] = res_int(&res[i], c);
        if (bundle_put(b, PI_NAMES[c], BUNDLE_I64, iv, (size_t)n))
            rc = st_fail(st, ST_NOMEM, "checkpoint: cannot add %s", PI_NAMES[c]);
    }
    for (int c = 0; c < PD_N && !rc; c++) {
        for (int i = 0; i < n; i++)
            dv[i] = *res_dbl((EvalResult *)&res[i], c);
        if (bundle_put(b, PD_NAMES[c], BUNDLE_F64, dv, (size_t)n))
            rc = st_fail(st, ST_NOMEM, "checkpoint: cannot add %s", PD_NAMES[c]);
    }
    if (!rc && species && bundle_put(b, "species", BUNDLE_I64, species, (size_t)n))
        rc = st_fail(st, ST_NOMEM, "checkpoint: cannot add species");
    free(iv);
    free(dv);
    return rc;
}

static int write_checkpoint(Master *m, Status *st)
{
    const MasterRun *r = m->r;
    Bundle neat, pop, champ, hist;
    bundle_init(&neat);
    bundle_init(&pop);
    bundle_init(&champ);
    bundle_init(&hist);
    const Genome **gs = malloc((size_t)(m->n > m->h.n ? m->n : m->h.n + 1) * sizeof *gs);
    int64_t *species = malloc((size_t)m->n * sizeof *species);
    int rc = 0;
    if (!gs || !species) {
        rc = st_fail(st, ST_NOMEM, "checkpoint: out of memory");
        goto done;
    }
    if ((rc = neat_pop_export(m->pop, &neat, st)))
        goto done;
    for (int i = 0; i < m->n; i++) {
        gs[i] = neat_pop_genome(m->pop, i);
        species[i] = neat_pop_species_of(m->pop, i);
    }
    if ((rc = ckpt_genomes_put(&pop, "", gs, m->n, st)) ||
        (rc = put_results(&pop, m->res, species, m->n, st)))
        goto done;
    gs[0] = &m->champ;
    double cf[3] = {m->champ_res.fitness, m->champ_res.d1, m->champ_res.d2};
    if ((rc = ckpt_genomes_put(&champ, "", gs, 1, st)) ||
        bundle_put(&champ, "fitness", BUNDLE_F64, &cf[0], 1) ||
        bundle_put(&champ, "d1", BUNDLE_F64, &cf[1], 1) ||
        bundle_put(&champ, "d2", BUNDLE_F64, &cf[2], 1) ||
        bundle_put(&champ, "generation", BUNDLE_I64, &m->champ_gen, 1)) {
        rc = rc ? rc : st_fail(st, ST_NOMEM, "checkpoint: cannot build /champion");
        goto done;
    }
    for (int c = 0; c < HI_N; c++)
        if (bundle_put(&hist, HI_NAMES[c], BUNDLE_I64, m->h.icol[c], (size_t)m->h.n)) {
            rc = st_fail(st, ST_NOMEM, "checkpoint: cannot add history %s", HI_NAMES[c]);
            goto done;
        }
    for (int c = 0; c < HD_N; c++)
        if (bundle_put(&hist, HD_NAMES[c], BUNDLE_F64, m->h.dcol[c], (size_t)m->h.n)) {
            rc = st_fail(st, ST_NOMEM, "checkpoint: cannot add history %s", HD_NAMES[c]);
            goto done;
        }
    for (int g = 0; g < m->h.n; g++)
        gs[g] = &m->h.champ[g];
    if ((rc = ckpt_genomes_put(&hist, "champion/", gs, m->h.n, st)))
        goto done;
    CkptMeta meta;
    memset(&meta, 0, sizeof meta);
    meta.config_hash = (char *)r->config_hash;
    meta.config_text = (char *)r->config_text;
    meta.config_resolved = (char *)r->config_resolved;
    meta.git_rev = (char *)r->git_rev;
    meta.scenario = (char *)r->scenario;
    meta.generation = m->gen_done;
    CkptGroup groups[4] = {{"neat", &neat}, {"population", &pop}, {"champion", &champ},
                           {"history", &hist}};
    /* No signal handler may interrupt a system call inside HDF5 (EINTR is
     * not retried there): stop requests wait until the file is in place. */
    sigset_t block, old;
    sigemptyset(&block);
    sigaddset(&block, SIGUSR1);
    sigaddset(&block, SIGTERM);
    sigaddset(&block, SIGINT);
    sigprocmask(SIG_BLOCK, &block, &old);
    rc = ckpt_write(r->out_dir, &meta, groups, 4, st);
    sigprocmask(SIG_SETMASK, &old, NULL);
    if (!rc)
        m->last_ckpt = m->gen_done;
done:
    free(gs);
    free(species);
    bundle_free(&neat);
    bundle_free(&pop);
    bundle_free(&champ);
    bundle_free(&hist);
    return rc;
}

/* ---- checkpoint: resume ------------------------------------------- */

static const BundleArray *need(const Bundle *b, const char *path, const char *group,
                               const char *name, BundleType t, size_t n, Status *st)
{
    const BundleArray *a = bundle_get(b, name, t);
    if (!a || a->n != n) {
        st_fail(st, ST_FORMAT, "%s: dataset /%s/%s: expected %zu %s values, found %s", path, group,
                name, n, t == BUNDLE_F64 ? "float64" : "int64", a ? "another length" : "none");
        return NULL;
    }
    return a;
}

static int load_state(Master *m, CkptFile *f, const CkptMeta *meta, const char *path, Status *st)
{
    Bundle nb, pb, cb, hb;
    bundle_init(&nb);
    bundle_init(&pb);
    bundle_init(&cb);
    bundle_init(&hb);
    int rc;
    if ((rc = ckpt_read_group(f, "neat", &nb, st)) || (rc = ckpt_read_group(f, "population", &pb, st)) ||
        (rc = ckpt_read_group(f, "champion", &cb, st)) || (rc = ckpt_read_group(f, "history", &hb, st)))
        goto done;
    m->pop = neat_pop_import(m->r->neat, &nb, st);
    if (!m->pop) {
        rc = st->code ? st->code : ST_FORMAT;
        goto done;
    }
    int G = (int)meta->generation;
    if (G < 1 || neat_pop_generation(m->pop) != G - 1) {
        rc = st_fail(st, ST_FORMAT, "%s: generation %d but the NEAT state is of generation %d", path, G,
                     neat_pop_generation(m->pop));
        goto done;
    }
    if ((rc = alloc_pop_arrays(m, st)))
        goto done;
    size_t n = (size_t)m->n;
    int np = ckpt_genomes_count(&pb, "", st);
    if (np != m->n) {
        rc = np < 0 ? ST_FORMAT
                    : st_fail(st, ST_FORMAT, "%s: /population holds %d genomes, NEAT %d", path, np, m->n);
        goto done;
    }
    const int64_t *pid = bundle_get(&pb, "genome_id", BUNDLE_I64)->data;
    for (int i = 0; i < m->n; i++) {
        if (pid[i] != neat_pop_genome(m->pop, i)->id) {
            rc = st_fail(st, ST_FORMAT, "%s: /population/genome_id[%d] = %lld, NEAT has %lld", path, i,
                         (long long)pid[i], (long long)neat_pop_genome(m->pop, i)->id);
            goto done;
        }
        m->res[i].genome_id = pid[i];
        m->res[i].generation = G - 1;
    }
    for (int c = 0; c < PI_N; c++) {
        const BundleArray *a = need(&pb, path, "population", PI_NAMES[c], BUNDLE_I64, n, st);
        if (!a) {
            rc = ST_FORMAT;
            goto done;
        }
        for (size_t i = 0; i < n; i++)
            res_set_int(&m->res[i], c, ((const int64_t *)a->data)[i]);
    }
    for (int c = 0; c < PD_N; c++) {
        const BundleArray *a = need(&pb, path, "population", PD_NAMES[c], BUNDLE_F64, n, st);
        if (!a) {
            rc = ST_FORMAT;
            goto done;
        }
        for (size_t i = 0; i < n; i++) {
            double v = ((const double *)a->data)[i];
            if (!isfinite(v) || v < 0) {
                rc = st_fail(st, ST_FORMAT, "%s: /population/%s[%zu] = %g: expected finite >= 0", path,
                             PD_NAMES[c], i, v);
                goto done;
            }
            *res_dbl(&m->res[i], c) = v;
        }
    }
    /* champion */
    const BundleArray *cf = need(&cb, path, "champion", "fitness", BUNDLE_F64, 1, st);
    const BundleArray *c1 = cf ? need(&cb, path, "champion", "d1", BUNDLE_F64, 1, st) : NULL;
    const BundleArray *c2 = c1 ? need(&cb, path, "champion", "d2", BUNDLE_F64, 1, st) : NULL;
    const BundleArray *cg = c2 ? need(&cb, path, "champion", "generation", BUNDLE_I64, 1, st) : NULL;
    if (!cg || ckpt_genomes_count(&cb, "", st) != 1 || (rc = ckpt_genome_get(&cb, "", 0, &m->champ, st))) {
        rc = rc ? rc : ST_FORMAT;
        goto done;
    }
    memset(&m->champ_res, 0, sizeof m->champ_res);
    m->champ_res.genome_id = m->champ.id;
    m->champ_res.fitness = *(const double *)cf->data;
    m->champ_res.d1 = *(const double *)c1->data;
    m->champ_res.d2 = *(const double *)c2->data;
    m->champ_gen = *(const int64_t *)cg->data;
    m->have_champ = 1;
    /* history */
    if ((rc = history_reserve(&m->h, G, st)))
        goto done;
    for (int c = 0; c < HI_N; c++) {
        const BundleArray *a = need(&hb, path, "history", HI_NAMES[c], BUNDLE_I64, (size_t)G, st);
        if (!a) {
            rc = ST_FORMAT;
            goto done;
        }
        memcpy(m->h.icol[c], a->data, (size_t)G * sizeof(int64_t));
    }
    for (int c = 0; c < HD_N; c++) {
        const BundleArray *a = need(&hb, path, "history", HD_NAMES[c], BUNDLE_F64, (size_t)G, st);
        if (!a) {
            rc = ST_FORMAT;
            goto done;
        }
        memcpy(m->h.dcol[c], a->data, (size_t)G * sizeof(double));
    }
    for (int g = 0; g < G; g++)
        if (m->h.icol[HI_GENERATION][g] != g) {
            rc = st_fail(st, ST_FORMAT, "%s: /history/generation[%d] = %lld", path, g,
                         (long long)m->h.icol[HI_GENERATION][g]);
            goto done;
        }
    int nc = ckpt_genomes_count(&hb, "champion/", st);
    if (nc != G) {
        rc = nc < 0 ? ST_FORMAT
                    : st_fail(st, ST_FORMAT, "%s: /history/champion holds %d genomes, expected %d", path,
                              nc, G);
        goto done;
    }
    for (int g = 0; g < G; g++) {
        genome_init(&m->h.champ[g]);
        m->h.n = g + 1;
        if ((rc = ckpt_genome_get(&hb, "champion/", g, &m->h.champ[g], st)))
            goto done;
    }
    m->gen_done = G;
    m->need_advance = 1;
    m->last_ckpt = G;
done:
    bundle_free(&nb);
    bundle_free(&pb);
    bundle_free(&cb);
    bundle_free(&hb);
    return rc;
}

static int exists(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0;
}

/* "; the previous checkpoint P (generation N) can be resumed: cp P C" */
static void offer_previous(const char *dir, Status *st)
{
    char prev[4200], cur[4200];
    snprintf(prev, sizeof prev, "%s/%s", dir, CKPT_PREV_FILE);
    snprintf(cur, sizeof cur, "%s/%s", dir, CKPT_FILE);
    if (!exists(prev) || !st)
        return;
    CkptMeta pm;
    Status ps;
    st_clear(&ps);
    CkptFile *pf = ckpt_open(prev, &pm, &ps);
    size_t len = strlen(st->msg);
    if (pf)
        snprintf(st->msg + len, sizeof st->msg - len,
                 "; the previous checkpoint %s (generation %lld) is intact: cp %s %s, then --resume",
                 prev, (long long)pm.generation, prev, cur);
    else
        snprintf(st->msg + len, sizeof st->msg - len, "; the previous checkpoint %s is damaged too",
                 prev);
    ckpt_close(pf);
    ckpt_meta_free(&pm);
}

/* Decides how the run starts; on resume loads the state. *fresh = 1 for a
 * new run. Nothing on disk is touched. */
static int prepare(Master *m, int *fresh, Status *st)
{
    const MasterRun *r = m->r;
    char cur[4200], prev[4200];
    snprintf(cur, sizeof cur, "%s/%s", r->out_dir, CKPT_FILE);
    snprintf(prev, sizeof prev, "%s/%s", r->out_dir, CKPT_PREV_FILE);
    *fresh = 0;
    if (!r->resume) {
        if (exists(cur) || exists(prev))
            return st_fail(st, ST_REFUSED, "%s holds a checkpoint (%s): pass --resume to continue "
                           "it or choose another --out; nothing was overwritten",
                           r->out_dir, exists(cur) ? CKPT_FILE : CKPT_PREV_FILE);
        *fresh = 1;
        return 0;
    }
    if (!exists(cur)) {
        if (exists(prev)) {
            st_fail(st, ST_REFUSED, "%s is missing", cur);
            offer_previous(r->out_dir, st);
            return ST_REFUSED;
        }
        log_info("--resume: no checkpoint in %s yet, starting the run", r->out_dir);
        *fresh = 1;
        return 0;
    }
    CkptMeta meta;
    CkptFile *f = ckpt_open(cur, &meta, st);
    if (!f) {
        int code = st->code ? st->code : ST_FORMAT;
        if (code != ST_REFUSED)
            offer_previous(r->out_dir, st);
        return code;
    }
    int rc = 0;
    if (strcmp(meta.config_hash, r->config_hash) != 0) {
        rc = st_fail(st, ST_REFUSED, "%s: config hash %s, this run's config hashes to %s (the "
                     "trajectory would differ; compare its config_resolved attribute with "
                     "`metamorph config CONFIG --dump`)", cur, meta.config_hash, r->config_hash);
    } else {
        if (strcmp(meta.git_rev, r->git_rev) != 0)
            log_warn("%s was written by git revision %s, this is %s: resuming anyway", cur,
                     meta.git_rev, r->git_rev);
        rc = load_state(m, f, &meta, cur, st);
    }
    ckpt_close(f);
    ckpt_meta_free(&meta);
    return rc;
}

/* ---- one generation ------------------------------------------------- */

static const Genome *pop_genome(void *ctx, int task)
{
    return neat_pop_genome(((const Master *)ctx)->pop, task);
}

static int find_prev(const Master *m, int64_t id)
{
    int lo = 0, hi = m->n_prev - 1;
    while (lo <= hi) {
        int mid = lo + (hi - lo) / 2;
        if (m->prev_id[mid] == id)
            return mid;
        if (m->prev_id[mid] < id)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

/* Expected cost: the genome's own last time if it was evaluated in the
 * previous generation (an elite), else genes x last generation's time per
 * gene (genes alone in generation 0). Only the order of work depends on
 * it, never a result. */
static void estimate_costs(Master *m)
{
    for (int i = 0; i < m->n; i++) {
        const Genome *g = neat_pop_genome(m->pop, i);
        m->ids[i] = g->id;
        double genes = (double)(g->n_nodes + genome_count_enabled(g));
        int k = find_prev(m, g->id);
        m->cost[i] = k >= 0 ? m->prev_cpu[k]
                            : (m->prev_cpu_per_gene > 0 ? m->prev_cpu_per_gene * genes : genes);
    }
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static void remember_costs(Master *m)
{
    /* ids sorted with their times: sort an index by id. */
    double sum_cpu = 0, sum_genes = 0;
    int64_t *pairs = malloc((size_t)m->n * 2 * sizeof *pairs);
    if (!pairs) {
        m->n_prev = 0;
        return;
    }
    for (int i = 0; i < m->n; i++) {
        const Genome *g = neat_pop_genome(m->pop, i);
        pairs[2 * i] = m->res[i].genome_id;
        pairs[2 * i + 1] = i;
        sum_cpu += m->res[i].cpu_seconds;
        sum_genes += (double)(g->n_nodes + genome_count_enabled(g));
    }
    qsort(pairs, (size_t)m->n, 2 * sizeof *pairs, cmp_i64);
    for (int i = 0; i < m->n; i++) {
        m->prev_id[i] = pairs[2 * i];
        m->prev_cpu[i] = m->res[pairs[2 * i + 1]].cpu_seconds;
    }
    m->n_prev = m->n;
    m->prev_cpu_per_gene = sum_genes > 0 ? sum_cpu / sum_genes : 0;
    free(pairs);
}

/* Untrusted numbers from an evaluation: non-finite or negative become 0
 * with the non-finite flag (never a crash, never NaN into NEAT). */
static int sanitize(EvalResult *r)
{
    int bad = 0;
    double *v[3] = {&r->fitness, &r->d1, &r->d2};
    for (int k = 0; k < 3; k++)
        if (!isfinite(*v[k]) || *v[k] < 0) {
            *v[k] = 0;
            bad = 1;
        }
    if (!isfinite(r->size_ratio) || r->size_ratio < 0) {
        r->size_ratio = 0;
        bad = 1;
    }
    if (bad) {
        r->flags |= EVAL_FLAG_NONFINITE;
        r->fitness = 0;
    }
    if (!isfinite(r->cpu_seconds) || r->cpu_seconds < 0)
        r->cpu_seconds = 0;
    return bad;
}

static int evaluate(Master *m, Status *st)
{
    m->cur_gen = (int32_t)neat_pop_generation(m->pop);
    estimate_costs(m);
    int rc = 0;
    if (m->n_workers == 0) {
        for (int i = 0; i < m->n && !rc; i++) {
            double t0 = comm_now();
            memset(&m->res[i], 0, sizeof m->res[i]);
            rc = m->r->eval(m->r->eval_ctx, neat_pop_genome(m->pop, i), m->cur_gen, &m->res[i], st);
            m->res[i].genome_id = m->ids[i];
            m->res[i].generation = m->cur_gen;
            if (m->res[i].cpu_seconds <= 0)
                m->res[i].cpu_seconds = comm_now() - t0;
        }
    } else {
        FarmMpi fm;
        memset(&fm, 0, sizeof fm);
        fm.genome = pop_genome;
        fm.ctx = m;
        fm.generation = m->cur_gen;
        fm.poll_us = m->r->farm->poll_us;
        fm.buf = m->buf; /* reuse one buffer across generations */
        fm.cap = m->cap;
        SchedOps ops = farm_mpi_ops(&fm);
        rc = sched_run(m->sched, &ops, m->n, m->ids, m->cost, m->cur_gen, m->res, NULL, st);
        m->buf = fm.buf;
        m->cap = fm.cap;
    }
    if (rc)
        return rc;
    int bad = 0;
    for (int i = 0; i < m->n; i++)
        bad += sanitize(&m->res[i]);
    if (bad)
        log_warn("generation %d: %d evaluation(s) gave non-finite or negative numbers: fitness 0",
                 (int)m->cur_gen, bad);
    return 0;
}

/* History row and champions of the generation just evaluated. */
static int record(Master *m, Status *st)
{
    int rc = history_reserve(&m->h, m->h.n + 1, st);
    if (rc)
        return rc;
    int best = 0;
    double sum_f = 0, sum_add = 0, sum_rem = 0, sum_ratio = 0;
    for (int i = 0; i < m->n; i++) {
        const EvalResult *e = &m->res[i];
        if (e->fitness > m->res[best].fitness)
            best = i;
        sum_f += e->fitness;
        sum_add += e->cells_added;
        sum_rem += e->cells_removed;
        sum_ratio += e->size_ratio;
    }
    const EvalResult *b = &m->res[best];
    int g = m->h.n;
    double n = (double)m->n;
    m->h.icol[HI_GENERATION][g] = m->cur_gen;
    m->h.icol[HI_N_SPECIES][g] = neat_pop_n_species(m->pop);
    m->h.icol[HI_LARVA][g] = b->cells_larva;
    m->h.icol[HI_ADULT][g] = b->cells_adult;
    m->h.icol[HI_ADDED][g] = b->cells_added;
    m->h.icol[HI_REMOVED][g] = b->cells_removed;
    m->h.icol[HI_CREATED][g] = b->cells_created;
    m->h.dcol[HD_BEST][g] = b->fitness;
    m->h.dcol[HD_MEAN][g] = sum_f / n;
    m->h.dcol[HD_D1][g] = b->d1;
    m->h.dcol[HD_D2][g] = b->d2;
    m->h.dcol[HD_RATIO][g] = b->size_ratio;
    m->h.dcol[HD_MEAN_ADDED][g] = sum_add / n;
    m->h.dcol[HD_MEAN_REMOVED][g] = sum_rem / n;
    m->h.dcol[HD_MEAN_RATIO][g] = sum_ratio / n;
    genome_init(&m->h.champ[g]);
    if (genome_copy(&m->h.champ[g], neat_pop_genome(m->pop, best)))
        return st_fail(st, ST_NOMEM, "history: out of memory for a champion");
    m->h.n = g + 1;
    if (!m->have_champ || b->fitness > m->champ_res.fitness) {
        if (genome_copy(&m->champ, neat_pop_genome(m->pop, best)))
            return st_fail(st, ST_NOMEM, "master: out of memory for the champion");
        m->champ_res = *b;
        m->champ_gen = m->cur_gen;
        m->have_champ = 1;
    }
    return 0;
}

static FILE *open_timings(const char *dir)
{
    char p[4200];
    snprintf(p, sizeof p, "%s/timings.csv", dir);
    int is_new = !exists(p);
    FILE *f = fopen(p, "a");
    if (!f) {
        log_warn("%s: cannot open (%s): no timings", p, strerror(errno));
        return NULL;
    }
    if (is_new)
        fprintf(f, "generation,wall_s,evaluations,evals_per_s,eval_cpu_s,max_eval_s,master_s,"
                   "workers\n");
    return f;
}

static void fmt_eta(double s, char *out, size_t n)
{
    if (!(s >= 0) || s > 1e8) {
        snprintf(out, n, "?");
        return;
    }
    long t = (long)(s + 0.5);
    snprintf(out, n, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
}

void master_stop_workers(void)
{
    Status st;
    st_clear(&st);
    for (int w = 1; w < comm_size(); w++)
        comm_send(w, COMM_TAG_STOP, NULL, 0, &st);
    comm_flush(&st);
}

int master_run(const MasterRun *r, MasterOutcome *outcome, Status *st)
{
    Master m;
    memset(&m, 0, sizeof m);
    genome_init(&m.champ);
    m.r = r;
    m.n_workers = comm_size() - 1;
    m.last_ckpt = -1;
    FILE *timings = NULL;
    int fresh = 0;
    int rc = 0;
    if (m.n_workers == 0 && !r->eval)
        rc = st_fail(st, ST_INVALID, "master: one rank and no in-process evaluation");
    if (!rc)
        rc = prepare(&m, &fresh, st);
    if (!rc && fresh) {
        m.pop = neat_pop_create(r->neat, r->n_inputs, r->n_outputs, r->seed, st);
        rc = m.pop ? alloc_pop_arrays(&m, st) : (st && st->code ? st->code : ST_INVALID);
    }
    if (!rc && m.n_workers > 0 && !(m.sched = sched_create(m.n_workers, r->farm->queue_depth, st)))
        rc = ST_NOMEM;
    if (rc)
        goto out;
    timings = open_timings(r->out_dir);
    if (!fresh && m.gen_done >= r->stop_generation)
        log_info("%s is at generation %d, the run stops at %d: nothing to do", r->out_dir,
                 m.gen_done, r->stop_generation);
    else if (!fresh)
        log_info("resuming %s at generation %d", r->out_dir, m.gen_done);
    double t_start = comm_now();
    int gens_this_run = 0;
    double *fit = malloc((size_t)m.n * sizeof *fit);
    if (!fit) {
        rc = st_fail(st, ST_NOMEM, "master: out of memory");
        goto out;
    }
    while (m.gen_done < r->stop_generation && !master_stop_requested()) {
        double t0 = comm_now();
        if (m.need_advance) {
            remember_costs(&m);
            for (int i = 0; i < m.n; i++)
                fit[i] = m.res[i].fitness;
            if ((rc = neat_pop_advance(m.pop, fit, st)))
                break;
            m.need_advance = 0;
        }
        double te0 = comm_now();
        if ((rc = evaluate(&m, st)))
            break;
        double te1 = comm_now();
        if ((rc = record(&m, st)))
            break;
        m.gen_done++;
        m.need_advance = 1;
        gens_this_run++;
        if (m.gen_done >= r->stop_generation || master_stop_requested() ||
            m.gen_done % r->checkpoint_every == 0)
            if ((rc = write_checkpoint(&m, st)))
                break;
        double t1 = comm_now(), wall = t1 - t0, cpu = 0, cpu_max = 0;
        for (int i = 0; i < m.n; i++) {
            cpu += m.res[i].cpu_seconds;
            if (m.res[i].cpu_seconds > cpu_max)
                cpu_max = m.res[i].cpu_seconds;
        }
        double eps = wall > 0 ? m.n / wall : 0;
        if (timings) {
            fprintf(timings, "%d,%.6f,%d,%.3f,%.6f,%.6f,%.6f,%d\n", m.gen_done - 1, wall, m.n, eps,
                    cpu, cpu_max, (te0 - t0) + (t1 - te1), m.n_workers);
            fflush(timings);
        }
        if (!r->quiet) {
            char eta[32];
            fmt_eta((t1 - t_start) / gens_this_run * (r->stop_generation - m.gen_done), eta,
                    sizeof eta);
            int g = m.h.n - 1;
            printf("gen %d/%d  best %.4g  mean %.4g  d1 %.4g  d2 %.4g  species %lld  evals/s %.1f  "
                   "ETA %s\n",
                   m.gen_done, r->stop_generation, m.h.dcol[HD_BEST][g], m.h.dcol[HD_MEAN][g],
                   m.h.dcol[HD_D1][g], m.h.dcol[HD_D2][g], (long long)m.h.icol[HI_N_SPECIES][g], eps,
                   eta);
            fflush(stdout);
        }
    }
    free(fit);
    if (!rc && m.gen_done > 0 && m.last_ckpt != m.gen_done)
        rc = write_checkpoint(&m, st);
    if (!rc && master_stop_requested() && m.gen_done < r->stop_generation)
        log_info("stop requested: checkpoint of generation %d written, exiting", m.gen_done);
out:
    if (timings)
        fclose(timings);
    if (m.n_workers > 0)
        master_stop_workers();
    if (!rc && outcome)
        *outcome = m.gen_done >= r->stop_generation ? MASTER_FINISHED : MASTER_STOPPED;
    master_free(&m);
    return rc;
}
