/* SPDX-License-Identifier: GPL-3.0-or-later */
/* record.c - genome tables and column tables (record.h). */
#include "common/record.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/schema.h"

/* ---- genome tables ---------------------------------------------------- */

/* The checkpoint writes the offsets first, the NEAT state the ids first:
 * each order is part of its file's bytes. */
const RecordGenomeNames record_genome_names_ckpt = {
    {SCHEMA_GT_GENOME_ID, SCHEMA_GT_NODE_OFFSET, SCHEMA_GT_CONN_OFFSET, SCHEMA_GT_NODE_ID,
     SCHEMA_GT_NODE_KIND, SCHEMA_GT_NODE_ACT, SCHEMA_GT_CONN_INNOV, SCHEMA_GT_CONN_IN,
     SCHEMA_GT_CONN_OUT, SCHEMA_GT_CONN_WEIGHT, SCHEMA_GT_CONN_ENABLED},
    {RG_NODE_OFFSET, RG_CONN_OFFSET, RG_GENOME_ID, RG_NODE_ID, RG_NODE_KIND, RG_NODE_ACT,
     RG_CONN_INNOV, RG_CONN_IN, RG_CONN_OUT, RG_CONN_WEIGHT, RG_CONN_ENABLED}};

const RecordGenomeNames record_genome_names_neat = {
    {SCHEMA_NEAT_GENOME_ID, SCHEMA_NEAT_NODE_OFFSET, SCHEMA_NEAT_CONN_OFFSET, SCHEMA_NEAT_NODE_ID,
     SCHEMA_NEAT_NODE_KIND, SCHEMA_NEAT_NODE_ACT, SCHEMA_NEAT_CONN_INNOV, SCHEMA_NEAT_CONN_IN,
     SCHEMA_NEAT_CONN_OUT, SCHEMA_NEAT_CONN_WEIGHT, SCHEMA_NEAT_CONN_ENABLED},
    {RG_GENOME_ID, RG_NODE_OFFSET, RG_CONN_OFFSET, RG_NODE_ID, RG_NODE_KIND, RG_NODE_ACT,
     RG_CONN_INNOV, RG_CONN_IN, RG_CONN_OUT, RG_CONN_WEIGHT, RG_CONN_ENABLED}};

static BundleType field_type(RecordGenomeField f)
{
    switch (f) {
    case RG_NODE_KIND:
    case RG_NODE_ACT:
    case RG_CONN_ENABLED: return BUNDLE_U8;
    case RG_CONN_WEIGHT: return BUNDLE_F64;
    default: return BUNDLE_I64;
    }
}

/* The flat arrays of n genomes, one per field. */
typedef struct Flat {
    void *col[RG_N];
    size_t len[RG_N];
} Flat;

static void flat_free(Flat *f)
{
    for (int k = 0; k < RG_N; k++)
        free(f->col[k]);
}

static int flat_fill(Flat *f, const Genome *const *gs, int n)
{
    size_t nn = 0, nc = 0;
    for (int i = 0; i < n; i++) {
        nn += (size_t)gs[i]->n_nodes;
        nc += (size_t)gs[i]->n_conns;
    }
    for (int k = 0; k < RG_N; k++) {
        size_t len = k == RG_GENOME_ID ? (size_t)n
                     : k == RG_NODE_OFFSET || k == RG_CONN_OFFSET ? (size_t)n + 1
                     : k <= RG_NODE_ACT ? nn : nc;
        f->len[k] = len;
        f->col[k] = malloc((len ? len : 1) * bundle_elem_size(field_type(k)));
        if (!f->col[k])
            return -1;
    }
    int64_t *gid = f->col[RG_GENOME_ID], *noff = f->col[RG_NODE_OFFSET], *coff = f->col[RG_CONN_OFFSET];
    int64_t *nid = f->col[RG_NODE_ID], *innov = f->col[RG_CONN_INNOV], *cin = f->col[RG_CONN_IN];
    int64_t *cout = f->col[RG_CONN_OUT];
    uint8_t *kind = f->col[RG_NODE_KIND], *act = f->col[RG_NODE_ACT], *en = f->col[RG_CONN_ENABLED];
    double *w = f->col[RG_CONN_WEIGHT];
    size_t a = 0, c = 0;
    noff[0] = coff[0] = 0;
    for (int i = 0; i < n; i++) {
        const Genome *g = gs[i];
        gid[i] = g->id;
        for (int k = 0; k < g->n_nodes; k++, a++) {
            nid[a] = g->nodes[k].id;
            kind[a] = g->nodes[k].kind;
            act[a] = g->nodes[k].act;
        }
        for (int k = 0; k < g->n_conns; k++, c++) {
            innov[c] = g->conns[k].innov;
            cin[c] = g->conns[k].in;
            cout[c] = g->conns[k].out;
            w[c] = g->conns[k].weight;
            en[c] = g->conns[k].enabled;
        }
        noff[i + 1] = (int64_t)a;
        coff[i + 1] = (int64_t)c;
    }
    return 0;
}

int record_genomes_put(Bundle *b, const RecordGenomeNames *names, const char *prefix,
                       const Genome *const *gs, int n, Status *st)
{
    Flat f;
    memset(&f, 0, sizeof f);
    int rc = 0;
    if (flat_fill(&f, gs, n))
        rc = st_fail(st, ST_NOMEM, "genome tables: out of memory for %d genomes", n);
    for (int k = 0; k < RG_N && !rc; k++) {
        RecordGenomeField fld = names->order[k];
        char full[BUNDLE_NAME_MAX];
        if ((size_t)snprintf(full, sizeof full, "%s%s", prefix, names->name[fld]) >= sizeof full ||
            bundle_put(b, full, field_type(fld), f.col[fld], f.len[fld]))
            rc = st_fail(st, ST_INVALID, "genome tables '%s': cannot add %s (bundle full, name "
                         "taken or out of memory)", prefix, names->name[fld]);
    }
    flat_free(&f);
    return rc;
}

static int offsets_ok(const int64_t *o, size_t n_genomes, size_t total)
{
    if (o[0] != 0 || (uint64_t)o[n_genomes] != total)
        return 0;
    for (size_t i = 0; i < n_genomes; i++)
        if (o[i + 1] < o[i])
            return 0;
    return 1;
}

int record_genomes_open(const Bundle *b, const RecordGenomeNames *names, const char *prefix,
                        const char *origin, RecordGenomes *t, Status *st)
{
    memset(t, 0, sizeof *t);
    snprintf(t->origin, sizeof t->origin, "%s", origin);
    const BundleArray *a[RG_N];
    for (int k = 0; k < RG_N; k++) {
        char full[BUNDLE_NAME_MAX];
        snprintf(full, sizeof full, "%s%s", prefix, names->name[k]);
        a[k] = bundle_get(b, full, field_type(k));
        if (!a[k])
            return st_fail(st, ST_FORMAT, "%s: dataset %s: expected a 1-D %s array, found none "
                           "or another type", origin, full,
                           field_type(k) == BUNDLE_U8 ? "uint8" : field_type(k) == BUNDLE_F64
                                                                    ? "float64" : "int64");
    }
    size_t n = a[RG_GENOME_ID]->n, nn = a[RG_NODE_ID]->n, nc = a[RG_CONN_INNOV]->n;
    static const int64_t zero[1] = {0};
    const void *d[RG_N];
    for (int k = 0; k < RG_N; k++)
        d[k] = a[k]->data ? a[k]->data : (const void *)zero;
    if (a[RG_NODE_KIND]->n != nn || a[RG_NODE_ACT]->n != nn || a[RG_CONN_IN]->n != nc ||
        a[RG_CONN_OUT]->n != nc || a[RG_CONN_WEIGHT]->n != nc || a[RG_CONN_ENABLED]->n != nc ||
        a[RG_NODE_OFFSET]->n != n + 1 || a[RG_CONN_OFFSET]->n != n + 1 ||
        !offsets_ok(d[RG_NODE_OFFSET], n, nn) || !offsets_ok(d[RG_CONN_OFFSET], n, nc) ||
        n > (size_t)INT32_MAX)
        return st_fail(st, ST_FORMAT, "%s: genome tables %s*: expected node and connection "
                       "columns of one length each and offsets ascending from 0 to them (%zu "
                       "genomes, %zu nodes, %zu connections)", origin, prefix, n, nn, nc);
    t->n = n, t->n_nodes = nn, t->n_conns = nc;
    t->gid = d[RG_GENOME_ID], t->noff = d[RG_NODE_OFFSET], t->coff = d[RG_CONN_OFFSET];
    t->nid = d[RG_NODE_ID], t->kind = d[RG_NODE_KIND], t->act = d[RG_NODE_ACT];
    t->innov = d[RG_CONN_INNOV], t->cin = d[RG_CONN_IN], t->cout = d[RG_CONN_OUT];
    t->weight = d[RG_CONN_WEIGHT], t->enabled = d[RG_CONN_ENABLED];
    return 0;
}

long record_genomes_find(const RecordGenomes *t, int64_t id)
{
    for (size_t i = 0; i < t->n; i++)
        if (t->gid[i] == id)
            return (long)i;
    return -1;
}

static int fits_i32(int64_t v) { return v >= INT32_MIN && v <= INT32_MAX; }

int record_genome_get(const RecordGenomes *t, size_t i, Genome *out, Status *st)
{
    genome_free(out);
    if (i >= t->n)
        return st_fail(st, ST_FORMAT, "%s: no genome %zu in tables of %zu", t->origin, i, t->n);
    int64_t n0 = t->noff[i], n1 = t->noff[i + 1], c0 = t->coff[i], c1 = t->coff[i + 1];
    long long gid = (long long)t->gid[i];
    if (n1 - n0 > GENOME_MAX_NODES || c1 - c0 > GENOME_MAX_CONNS)
        return st_fail(st, ST_FORMAT, "%s: genome %lld: %lld nodes, %lld connections, expected "
                       "at most %d and %d", t->origin, gid, (long long)(n1 - n0),
                       (long long)(c1 - c0), GENOME_MAX_NODES, GENOME_MAX_CONNS);
    Genome g;
    genome_init(&g);
    g.id = t->gid[i];
    int rc = 0;
    for (int64_t k = n0; k < n1 && !rc; k++) {
        if (!fits_i32(t->nid[k]) || t->kind[k] > NODE_OUTPUT)
            rc = st_fail(st, ST_FORMAT, "%s: genome %lld: node %lld has id %lld, kind %u: "
                         "expected a 32-bit id and kind 0..3", t->origin, gid, (long long)(k - n0),
                         (long long)t->nid[k], t->kind[k]);
        else if (genome_add_node(&g, (int32_t)t->nid[k], (NodeKind)t->kind[k],
                                 (Activation)t->act[k]) < 0)
            rc = ST_NOMEM;
        else {
            g.n_inputs += t->kind[k] == NODE_INPUT || t->kind[k] == NODE_BIAS;
            g.n_outputs += t->kind[k] == NODE_OUTPUT;
        }
    }
    for (int64_t k = c0; k < c1 && !rc; k++) {
        if (!fits_i32(t->cin[k]) || !fits_i32(t->cout[k]))
            rc = st_fail(st, ST_FORMAT, "%s: genome %lld: connection %lld (%lld -> %lld): "
                         "expected 32-bit node ids", t->origin, gid, (long long)(k - c0),
                         (long long)t->cin[k], (long long)t->cout[k]);
        /* genome_add_conn keeps the genes sorted: an unsorted table is
           refused here rather than silently repaired */
        else if ((k > c0 && t->innov[k] <= t->innov[k - 1]) || t->enabled[k] > 1)
            rc = st_fail(st, ST_FORMAT, "%s: genome %lld: connection %lld (innovation %lld, "
                         "enabled %u): expected innovations ascending and enabled 0 or 1",
                         t->origin, gid, (long long)(k - c0), (long long)t->innov[k],
                         t->enabled[k]);
        else if (genome_add_conn(&g, t->innov[k], (int32_t)t->cin[k], (int32_t)t->cout[k],
                                 t->weight[k], t->enabled[k]) < 0)
            rc = ST_NOMEM;
    }
    if (rc == ST_NOMEM)
        rc = st_fail(st, ST_NOMEM, "%s: out of memory for genome %lld", t->origin, gid);
    if (!rc)
        rc = genome_validate(&g, t->origin, st);
    if (rc) {
        genome_free(&g);
        return rc;
    }
    *out = g;
    return 0;
}

/* ---- column tables ---------------------------------------------------- */

#define R(f) offsetof(EvalResult, f)
const RecordCol record_result_cols[] = {
    {"flags", REC_U32, R(flags), REC_CKPT, "EVAL_FLAG_* (common/result.h); 0 = clean"},
    {"cells_larva", REC_I32, R(cells_larva), REC_CKPT, "live cells at the end of the larva's development"},
    {"cells_adult", REC_I32, R(cells_adult), REC_CKPT, "live cells at the end of the adult's development"},
    {"cells_added", REC_I32, R(cells_added), REC_CKPT, "cells created during metamorphosis"},
    {"cells_removed", REC_I32, R(cells_removed), REC_CKPT, "cells dead by apoptosis during metamorphosis"},
    {"cells_created", REC_I32, R(cells_created), REC_CKPT, "cells ever created (including the first)"},
    {SCHEMA_RES_FITNESS, REC_F64, R(fitness), REC_CKPT | REC_NONNEG | REC_CHAMPION, "sqrt(d1 d2), x penalty"},
    {"d1", REC_F64, R(d1), REC_CKPT | REC_NONNEG | REC_CHAMPION, "distance of stage 1 (larva), L"},
    {"d2", REC_F64, R(d2), REC_CKPT | REC_NONNEG | REC_CHAMPION, "distance of stage 2 (adult), L"},
    {"size_ratio", REC_F64, R(size_ratio), REC_CKPT | REC_NONNEG, "cells_adult / cells_larva"},
    {"genome_id", REC_I64, R(genome_id), 0, "the genome evaluated"},
    {"generation", REC_I32, R(generation), 0, "the generation it was evaluated in"},
    {"masses_larva", REC_I32, R(masses_larva), 0, "point masses of the larva's soft body"},
    {"masses_adult", REC_I32, R(masses_adult), 0, "point masses of the adult's soft body"},
    {"sim_seconds", REC_F64, R(sim_seconds), 0, "simulated locomotion time, s"},
    {"cpu_seconds", REC_F64, R(cpu_seconds), 0, "the evaluation's CPU time on its worker, s (never "
                                                "in a checkpoint: it depends on the clock)"},
    {"n_stages", REC_I32, R(n_stages), 0, "stages of the life (the file: the columns of the stage_* datasets)"},
    {"stage_distance", REC_F64, R(stage_distance), REC_CKPT | REC_NONNEG | REC_CHAMPION | REC_STAGES,
     "each stage's distance, L (0: a grow stage, no body, a flagged run)"},
    {"stage_cells", REC_I32, R(stage_cells), REC_CKPT | REC_STAGES,
     "live cells at the end of each stage's development"},
    {"stage_added", REC_I32, R(stage_added), REC_CKPT | REC_STAGES,
     "cells created during each stage's development (stage 1: besides the first cell)"},
    {"stage_removed", REC_I32, R(stage_removed), REC_CKPT | REC_STAGES,
     "cells dead by apoptosis during each stage's development"},
    {"stage_flags", REC_U32, R(stage_flags), REC_CKPT | REC_STAGES, "EVAL_FLAG_* of each stage"},
    {"stage_masses", REC_I32, R(stage_masses), REC_STAGES, "point masses of each stage's soft body"},
    {"stage_dx", REC_F64, R(stage_dx), REC_STAGES | REC_BEHAVIOUR,
     "each stage's centre-of-mass displacement along x after the warm-up (first run), L"},
    {"stage_dy", REC_F64, R(stage_dy), REC_STAGES | REC_BEHAVIOUR, "the same along y, L"},
};
#undef R
const int record_result_n_cols = (int)(sizeof record_result_cols / sizeof record_result_cols[0]);

#define H(f) offsetof(RecordHistoryRow, f)
const RecordCol record_history_cols[] = {
    {SCHEMA_HIST_GENERATION, REC_I64, H(generation), REC_CKPT, "the row's generation (row g holds g)"},
    {"n_species", REC_I64, H(n_species), REC_CKPT, "species after speciation"},
    {"best_cells_larva", REC_I64, H(best_cells_larva), REC_CKPT, "the best genome's cells_larva"},
    {"best_cells_adult", REC_I64, H(best_cells_adult), REC_CKPT, "its cells_adult"},
    {"best_cells_added", REC_I64, H(best_cells_added), REC_CKPT, "its cells_added"},
    {"best_cells_removed", REC_I64, H(best_cells_removed), REC_CKPT, "its cells_removed"},
    {"best_cells_created", REC_I64, H(best_cells_created), REC_CKPT, "its cells_created"},
    {"best_fitness", REC_F64, H(best_fitness), REC_CKPT, "the best fitness"},
    {"mean_fitness", REC_F64, H(mean_fitness), REC_CKPT, "the population's mean fitness"},
    {"best_d1", REC_F64, H(best_d1), REC_CKPT, "the best genome's d1"},
    {"best_d2", REC_F64, H(best_d2), REC_CKPT, "its d2"},
    {"best_size_ratio", REC_F64, H(best_size_ratio), REC_CKPT, "its size_ratio"},
    {"mean_cells_added", REC_F64, H(mean_cells_added), REC_CKPT, "population mean of cells_added"},
    {"mean_cells_removed", REC_F64, H(mean_cells_removed), REC_CKPT, "mean of cells_removed"},
    {"mean_size_ratio", REC_F64, H(mean_size_ratio), REC_CKPT, "mean of size_ratio"},
    {"champion_quarter_d1", REC_F64, H(champion_quarter_d1), REC_CKPT,
     "the best genome's d1 at a quarter of the step ([run] step_guard; NaN when off)"},
    {"champion_quarter_d2", REC_F64, H(champion_quarter_d2), REC_CKPT, "its d2 likewise"},
    {"champion_step_error_d1", REC_F64, H(champion_step_error_d1), REC_CKPT,
     "(best_d1 - champion_quarter_d1) / champion_quarter_d1: > 0 when the run's step flatters "
     "stage 1 (inf when only the quarter step gives 0; 0 when both do)"},
    {"champion_step_error_d2", REC_F64, H(champion_step_error_d2), REC_CKPT, "the same for stage 2"},
    {"best_stage_distance", REC_F64, H(best_stage_distance), REC_CKPT | REC_STAGES,
     "the best genome's distance in each stage"},
    {"best_stage_cells", REC_I64, H(best_stage_cells), REC_CKPT | REC_STAGES,
     "its live cells at the end of each stage's development"},
    {"best_stage_added", REC_I64, H(best_stage_added), REC_CKPT | REC_STAGES,
     "its cells created during each stage's development (stage k > 1: the transition k-1 -> k)"},
    {"best_stage_removed", REC_I64, H(best_stage_removed), REC_CKPT | REC_STAGES,
     "its cells removed by apoptosis during each stage's development"},
    {"mean_stage_added", REC_F64, H(mean_stage_added), REC_CKPT | REC_STAGES,
     "population mean of stage_added"},
    {"mean_stage_removed", REC_F64, H(mean_stage_removed), REC_CKPT | REC_STAGES,
     "population mean of stage_removed"},
    {"champion_quarter_stage_distance", REC_F64, H(champion_quarter_stage_distance),
     REC_CKPT | REC_STAGES, "the best genome's distance in each stage at a quarter of the step "
     "([run] step_guard; NaN when off)"},
    {"champion_step_error_stage", REC_F64, H(champion_step_error_stage), REC_CKPT | REC_STAGES,
     "(best_stage_distance - champion_quarter_stage_distance) / champion_quarter_stage_distance, as "
     "champion_step_error_d1"},
};
#undef H
const int record_history_n_cols = (int)(sizeof record_history_cols / sizeof record_history_cols[0]);

size_t record_type_bytes(RecordType t) { return t == REC_I32 || t == REC_U32 ? 4 : 8; }

int record_col_count(const RecordCol *col) { return col->flags & REC_STAGES ? RESULT_MAX_STAGES : 1; }

static char *field_at(const RecordCol *col, const void *row, int k)
{
    return (char *)row + col->offset + (size_t)k * record_type_bytes(col->type);
}

int64_t record_get_i64(const RecordCol *col, const void *row, int k)
{
    const char *p = field_at(col, row, k);
    switch (col->type) {
    case REC_I32: { int32_t v; memcpy(&v, p, 4); return v; }
    case REC_U32: { uint32_t v; memcpy(&v, p, 4); return v; }
    case REC_I64: { int64_t v; memcpy(&v, p, 8); return v; }
    default: { double v; memcpy(&v, p, 8); return (int64_t)v; }
    }
}

double record_get_f64(const RecordCol *col, const void *row, int k)
{
    if (col->type != REC_F64)
        return (double)record_get_i64(col, row, k);
    double v;
    memcpy(&v, field_at(col, row, k), 8);
    return v;
}

void record_set_i64(const RecordCol *col, void *row, int k, int64_t v)
{
    char *p = field_at(col, row, k);
    switch (col->type) {
    case REC_I32: { int32_t x = (int32_t)v; memcpy(p, &x, 4); break; }
    case REC_U32: { uint32_t x = (uint32_t)v; memcpy(p, &x, 4); break; }
    case REC_I64: memcpy(p, &v, 8); break;
    default: { double x = (double)v; memcpy(p, &x, 8); break; }
    }
}

void record_set_f64(const RecordCol *col, void *row, int k, double v)
{
    if (col->type != REC_F64) {
        record_set_i64(col, row, k, (int64_t)v);
        return;
    }
    memcpy(field_at(col, row, k), &v, 8);
}

static int wanted(const RecordCol *c, unsigned want) { return (c->flags & want) == want; }

int record_cols_put(Bundle *b, const RecordCol *cols, int n_cols, unsigned want, const void *rows,
                    size_t stride, size_t n, int n_stages, Status *st)
{
    if (n_stages < 1 || n_stages > RESULT_MAX_STAGES)
        return st_fail(st, ST_INVALID, "columns: %d stages, expected 1..%d", n_stages,
                       RESULT_MAX_STAGES);
    size_t per = (size_t)n_stages;
    void *buf = malloc((n ? n : 1) * per * 8);
    int rc = buf ? 0 : st_fail(st, ST_NOMEM, "columns: out of memory for %zu rows", n);
    for (int c = 0; c < n_cols && !rc; c++) {
        const RecordCol *col = &cols[c];
        if (!wanted(col, want))
            continue;
        int f64 = col->type == REC_F64, staged = (col->flags & REC_STAGES) != 0;
        int m = staged ? n_stages : 1;
        for (size_t i = 0; i < n; i++) {
            const void *row = (const char *)rows + i * stride;
            for (int k = 0; k < m; k++) {
                if (f64)
                    ((double *)buf)[i * (size_t)m + (size_t)k] = record_get_f64(col, row, k);
                else
                    ((int64_t *)buf)[i * (size_t)m + (size_t)k] = record_get_i64(col, row, k);
            }
        }
        BundleType bt = f64 ? BUNDLE_F64 : BUNDLE_I64;
        if (staged ? bundle_put_rows(b, col->name, bt, buf, n, per) : bundle_put(b, col->name, bt, buf, n))
            rc = st_fail(st, ST_NOMEM, "columns: cannot add %s (bundle full or out of memory)",
                         col->name);
    }
    free(buf);
    return rc;
}

int record_cols_get(const Bundle *b, const RecordCol *cols, int n_cols, unsigned want, void *rows,
                    size_t stride, size_t n, int n_stages, const char *origin, Status *st)
{
    if (n_stages < 1 || n_stages > RESULT_MAX_STAGES)
        return st_fail(st, ST_INVALID, "%s: %d stages, expected 1..%d", origin, n_stages,
                       RESULT_MAX_STAGES);
    for (int c = 0; c < n_cols; c++) {
        const RecordCol *col = &cols[c];
        if (!wanted(col, want))
            continue;
        int f64 = col->type == REC_F64, staged = (col->flags & REC_STAGES) != 0;
        size_t m = staged ? (size_t)n_stages : 1;
        const BundleArray *a = bundle_get(b, col->name, f64 ? BUNDLE_F64 : BUNDLE_I64);
        if (!a || a->cols != (staged ? m : 0) || a->n != n * m) {
            const char *type = f64 ? "float64" : "int64";
            if (staged)
                return st_fail(st, ST_FORMAT, "%s/%s: expected %zu x %zu %s values (genomes or "
                               "generations x stages), found %s", origin, col->name, n, m, type,
                               a ? "another shape" : "none");
            return st_fail(st, ST_FORMAT, "%s/%s: expected %zu %s values, found %s", origin,
                           col->name, n, type, a ? "another length" : "none");
        }
        for (size_t i = 0; i < n; i++) {
            void *row = (char *)rows + i * stride;
            for (int k = 0; k < record_col_count(col); k++) {
                size_t at = i * m + (size_t)k;
                if ((size_t)k >= m) {
                    record_set_i64(col, row, k, 0);
                    continue;
                }
                if (!f64) {
                    record_set_i64(col, row, k, ((const int64_t *)a->data)[at]);
                    continue;
                }
                double v = ((const double *)a->data)[at];
                if ((col->flags & REC_NONNEG) && (!isfinite(v) || v < 0)) {
                    if (staged)
                        return st_fail(st, ST_FORMAT, "%s/%s[%zu][%d] = %g: expected finite >= 0",
                                       origin, col->name, i, k, v);
                    return st_fail(st, ST_FORMAT, "%s/%s[%zu] = %g: expected finite >= 0", origin,
                                   col->name, i, v);
                }
                record_set_f64(col, row, k, v);
            }
        }
    }
    return 0;
}
