/* SPDX-License-Identifier: GPL-3.0-or-later */
/* master_ckpt.c - the master's checkpoint (master_internal.h;
 * docs/evolve.md has the layout): the groups /neat, /population, /champion and /history (and
 * /novelty with [neat] selection = novelty) written through common/ckpt, and a resume that checks every dataset
 * before the run continues from it. */
#include "master_internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/ckpt.h"
#include "common/log.h"
#include "common/record.h"
#include "common/schema.h"

#define RESULT_COLS record_result_cols, record_result_n_cols
#define HISTORY_COLS record_history_cols, record_history_n_cols
#define GT (&record_genome_names_ckpt)

int master_ckpt_write(Master *m, Status *st)
{
    const MasterRun *r = m->r;
    const int S = r->n_stages;
    Bundle neat, pop, champ, hist, nov;
    bundle_init(&neat);
    bundle_init(&pop);
    bundle_init(&champ);
    bundle_init(&hist);
    bundle_init(&nov);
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
    size_t n = (size_t)m->n;
    if ((rc = record_genomes_put(&pop, GT, "", gs, m->n, st)) ||
        (rc = record_cols_put(&pop, RESULT_COLS, REC_CKPT, m->res, sizeof *m->res, n, S, st)))
        goto done;
    if (bundle_put(&pop, SCHEMA_POP_SPECIES, BUNDLE_I64, species, n)) {
        rc = st_fail(st, ST_NOMEM, "checkpoint: cannot add %s", SCHEMA_POP_SPECIES);
        goto done;
    }
    gs[0] = &m->champ;
    if ((rc = record_genomes_put(&champ, GT, "", gs, 1, st)) ||
        (rc = record_cols_put(&champ, RESULT_COLS, REC_CHAMPION, &m->champ_res, 0, 1, S, st)))
        goto done;
    if (bundle_put(&champ, SCHEMA_CHAMP_GENERATION, BUNDLE_I64, &m->champ_gen, 1)) {
        rc = st_fail(st, ST_NOMEM, "checkpoint: cannot build /%s", SCHEMA_GROUP_CHAMPION);
        goto done;
    }
    if ((rc = record_cols_put(&hist, HISTORY_COLS, REC_CKPT, m->h.row, sizeof *m->h.row,
                              (size_t)m->h.n, S, st)))
        goto done;
    for (int g = 0; g < m->h.n; g++)
        gs[g] = &m->h.champ[g];
    if ((rc = record_genomes_put(&hist, GT, SCHEMA_HISTORY_CHAMPION_PREFIX, gs, m->h.n, st)) ||
        (rc = master_pareto_put(m, &hist, st)))
        goto done;
    CkptMeta meta;
    memset(&meta, 0, sizeof meta);
    meta.config_hash = (char *)r->config_hash;
    meta.config_text = (char *)r->config_text;
    meta.config_resolved = (char *)r->config_resolved;
    meta.git_rev = (char *)r->git_rev;
    meta.scenario = (char *)r->scenario;
    meta.stages = (char *)r->stages;
    meta.generation = m->gen_done;
    if ((rc = master_novelty_put(m, &nov, &pop, st)))
        goto done;
    CkptGroup groups[5] = {{SCHEMA_GROUP_NEAT, &neat},
                           {SCHEMA_GROUP_POPULATION, &pop},
                           {SCHEMA_GROUP_CHAMPION, &champ},
                           {SCHEMA_GROUP_HISTORY, &hist},
                           {SCHEMA_GROUP_NOVELTY, &nov}};
    int n_groups = r->neat->selection == NEAT_SELECT_NOVELTY ? 5 : 4;
    /* No signal handler may interrupt a system call inside HDF5 (EINTR is
     * not retried there): stop requests wait until the file is in place. */
    sigset_t block, old;
    sigemptyset(&block);
    sigaddset(&block, SIGUSR1);
    sigaddset(&block, SIGTERM);
    sigaddset(&block, SIGINT);
    sigprocmask(SIG_BLOCK, &block, &old);
    rc = ckpt_write(r->out_dir, &meta, groups, n_groups, st);
    sigprocmask(SIG_SETMASK, &old, NULL);
    if (!rc)
        m->last_ckpt = m->gen_done;
    else if (rc == ST_IO)
        m->write_failed = 1;
done:
    free(gs);
    free(species);
    bundle_free(&neat);
    bundle_free(&pop);
    bundle_free(&champ);
    bundle_free(&hist);
    bundle_free(&nov);
    return rc;
}

/* /neat and /population: the NEAT state of generation G - 1, then each
 * genome's id and result columns, checked against it. */
static int load_population(Master *m, const Bundle *nb, const Bundle *pb, int G, const char *path,
                           Status *st)
{
    m->pop = neat_pop_import(m->r->neat, nb, st);
    if (!m->pop)
        return st->code ? st->code : ST_FORMAT;
    if (G < 1 || neat_pop_generation(m->pop) != G - 1)
        return st_fail(st, ST_FORMAT, "%s: generation %d but the NEAT state is of generation %d", path, G,
                       neat_pop_generation(m->pop));
    int rc = master_alloc_pop_arrays(m, st);
    if (rc)
        return rc;
    char origin[4400];
    snprintf(origin, sizeof origin, "%s: /%s", path, SCHEMA_GROUP_POPULATION);
    RecordGenomes t;
    if ((rc = record_genomes_open(pb, GT, "", origin, &t, st)))
        return rc;
    if (t.n != (size_t)m->n)
        return st_fail(st, ST_FORMAT, "%s holds %zu genomes, NEAT %d", origin, t.n, m->n);
    for (int i = 0; i < m->n; i++) {
        if (t.gid[i] != neat_pop_genome(m->pop, i)->id)
            return st_fail(st, ST_FORMAT, "%s/%s[%d] = %lld, NEAT has %lld", origin,
                           SCHEMA_GT_GENOME_ID, i, (long long)t.gid[i],
                           (long long)neat_pop_genome(m->pop, i)->id);
        m->res[i].genome_id = t.gid[i];
        m->res[i].generation = G - 1;
        m->res[i].n_stages = m->r->n_stages;
    }
    rc = record_cols_get(pb, RESULT_COLS, REC_CKPT, m->res, sizeof *m->res, (size_t)m->n,
                         m->r->n_stages, origin, st);
    if (!rc && m->r->neat->selection == NEAT_SELECT_NOVELTY) /* the behaviours */
        rc = record_cols_get(pb, RESULT_COLS, REC_BEHAVIOUR, m->res, sizeof *m->res, (size_t)m->n,
                             m->r->n_stages, origin, st);
    return rc;
}

/* /champion: the best-ever genome and its scores. */
static int load_champion(Master *m, const Bundle *cb, const char *path, Status *st)
{
    char origin[4400];
    snprintf(origin, sizeof origin, "%s: /%s", path, SCHEMA_GROUP_CHAMPION);
    EvalResult cr;
    memset(&cr, 0, sizeof cr);
    const BundleArray *cg = bundle_get(cb, SCHEMA_CHAMP_GENERATION, BUNDLE_I64);
    RecordGenomes t;
    int rc = record_cols_get(cb, RESULT_COLS, REC_CHAMPION, &cr, 0, 1, m->r->n_stages, origin, st);
    if (!rc && (!cg || cg->n != 1))
        rc = st_fail(st, ST_FORMAT, "%s/%s: expected 1 int64 value, found %s", origin,
                     SCHEMA_CHAMP_GENERATION, cg ? "another length" : "none");
    if (!rc)
        rc = record_genomes_open(cb, GT, "", origin, &t, st);
    if (!rc && t.n != 1)
        rc = st_fail(st, ST_FORMAT, "%s holds %zu genomes, expected 1", origin, t.n);
    if (!rc)
        rc = record_genome_get(&t, 0, &m->champ, st);
    if (rc)
        return rc;
    m->champ_res = cr;
    m->champ_res.genome_id = m->champ.id;
    m->champ_res.n_stages = m->r->n_stages;
    m->champ_gen = *(const int64_t *)cg->data;
    m->have_champ = 1;
    return 0;
}

/* /history: G rows (generation g in row g), G champions, and nsga2's
 * Pareto front. */
static int load_history(Master *m, const Bundle *hb, int G, const char *path, Status *st)
{
    int rc = master_history_reserve(&m->h, G, st);
    if (rc)
        return rc;
    char origin[4400];
    snprintf(origin, sizeof origin, "%s: /%s", path, SCHEMA_GROUP_HISTORY);
    if ((rc = record_cols_get(hb, HISTORY_COLS, REC_CKPT, m->h.row, sizeof *m->h.row, (size_t)G,
                              m->r->n_stages, origin, st)))
        return rc;
    for (int g = 0; g < G; g++)
        if (m->h.row[g].generation != g)
            return st_fail(st, ST_FORMAT, "%s/generation[%d] = %lld", origin, g,
                           (long long)m->h.row[g].generation);
    snprintf(origin, sizeof origin, "%s: /%s", path, SCHEMA_GROUP_HISTORY_CHAMPION);
    RecordGenomes t;
    if ((rc = record_genomes_open(hb, GT, SCHEMA_HISTORY_CHAMPION_PREFIX, origin, &t, st)))
        return rc;
    if (t.n != (size_t)G)
        return st_fail(st, ST_FORMAT, "%s holds %zu genomes, expected %d", origin, t.n, G);
    for (int g = 0; g < G; g++) {
        genome_init(&m->h.champ[g]);
        m->h.n = g + 1;
        if ((rc = record_genome_get(&t, (size_t)g, &m->h.champ[g], st)))
            return rc;
    }
    return master_pareto_get(m, hb, G, path, st);
}

/* The whole state of the checkpoint f (generation meta->generation), in
 * the order the groups depend on each other. */
static int load_state(Master *m, CkptFile *f, const CkptMeta *meta, const char *path, Status *st)
{
    Bundle nb, pb, cb, hb, vb;
    bundle_init(&nb);
    bundle_init(&pb);
    bundle_init(&cb);
    bundle_init(&hb);
    bundle_init(&vb);
    int G = (int)meta->generation;
    int novelty = m->r->neat->selection == NEAT_SELECT_NOVELTY;
    int rc;
    if ((rc = ckpt_read_group(f, SCHEMA_GROUP_NEAT, &nb, st)) ||
        (rc = ckpt_read_group(f, SCHEMA_GROUP_POPULATION, &pb, st)) ||
        (rc = ckpt_read_group(f, SCHEMA_GROUP_CHAMPION, &cb, st)) ||
        (rc = ckpt_read_group(f, SCHEMA_GROUP_HISTORY, &hb, st)) ||
        (novelty && (rc = ckpt_read_group(f, SCHEMA_GROUP_NOVELTY, &vb, st))) ||
        (rc = load_population(m, &nb, &pb, G, path, st)) || (rc = load_champion(m, &cb, path, st)) ||
        (rc = load_history(m, &hb, G, path, st)) || (rc = master_novelty_get(m, &vb, G, path, st)))
        goto done;
    m->gen_done = G;
    m->need_advance = 1;
    m->last_ckpt = G;
done:
    bundle_free(&nb);
    bundle_free(&pb);
    bundle_free(&cb);
    bundle_free(&hb);
    bundle_free(&vb);
    return rc;
}

/* "; the previous checkpoint P (generation N) can be resumed: cp P C" */
static void offer_previous(const char *dir, Status *st)
{
    char prev[4200], cur[4200];
    snprintf(prev, sizeof prev, "%s/%s", dir, CKPT_PREV_FILE);
    snprintf(cur, sizeof cur, "%s/%s", dir, CKPT_FILE);
    if (!master_exists(prev) || !st)
        return;
    CkptMeta pm;
    Status ps;
    st_clear(&ps);
    CkptFile *pf = ckpt_open(prev, &pm, &ps);
    size_t len = strlen(st->msg);
    if (pf)
        snprintf(st->msg + len, sizeof st->msg - len,
                 "; the previous checkpoint %s (%lld generations done) is intact: cp %s %s, then --resume",
                 prev, (long long)pm.generation, prev, cur);
    else
        snprintf(st->msg + len, sizeof st->msg - len, "; the previous checkpoint %s is damaged too",
                 prev);
    ckpt_close(pf);
    ckpt_meta_free(&pm);
}

int master_ckpt_prepare(Master *m, int *fresh, Status *st)
{
    const MasterRun *r = m->r;
    char cur[4200], prev[4200];
    snprintf(cur, sizeof cur, "%s/%s", r->out_dir, CKPT_FILE);
    snprintf(prev, sizeof prev, "%s/%s", r->out_dir, CKPT_PREV_FILE);
    *fresh = 0;
    if (!r->resume) {
        if (master_exists(cur) || master_exists(prev))
            return st_fail(st, ST_REFUSED, "%s holds a checkpoint (%s): pass --resume to continue "
                           "it or choose another --out; nothing was overwritten",
                           r->out_dir, master_exists(cur) ? CKPT_FILE : CKPT_PREV_FILE);
        *fresh = 1;
        return 0;
    }
    if (!master_exists(cur)) {
        if (master_exists(prev)) {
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
