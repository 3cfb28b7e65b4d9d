/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_record.c - the record layer (common/record.h): genome tables round
 * trip under both name sets, every reader's check refuses what
 * genome_validate refuses (a cycle, a node id twice: the checks the old
 * checkpoint reader lacked), the column tables round trip EvalResult and
 * history rows and cover every field, and tools/mm_schema.py agrees with
 * the C names. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/ckpt.h"
#include "common/record.h"
#include "common/schema.h"
#include "common/wire.h"

/* 2 inputs (bias first), 1 output, one hidden node: 0,1 -> 3 -> 2. */
static void sample(Genome *g, int64_t id)
{
    genome_init(g);
    assert_int_equal(genome_make_io(g, 2, 1, 1, ACT_SIGMOID), 0);
    g->id = id;
    assert_true(genome_add_node(g, 3, NODE_HIDDEN, ACT_SIGNED_SIGMOID) >= 0);
    assert_true(genome_add_conn(g, 1, 0, 3, 0.5, 1) >= 0);
    assert_true(genome_add_conn(g, 2, 1, 3, -1.25, 0) >= 0);
    assert_true(genome_add_conn(g, 3, 3, 2, 2.0, 1) >= 0);
}

static void assert_same_genome(const Genome *a, const Genome *b)
{
    assert_int_equal(a->id, b->id);
    assert_int_equal(a->n_inputs, b->n_inputs);
    assert_int_equal(a->n_outputs, b->n_outputs);
    assert_int_equal(a->n_nodes, b->n_nodes);
    assert_int_equal(a->n_conns, b->n_conns);
    assert_memory_equal(a->nodes, b->nodes, (size_t)a->n_nodes * sizeof *a->nodes);
    for (int i = 0; i < a->n_conns; i++) {
        assert_int_equal(a->conns[i].innov, b->conns[i].innov);
        assert_int_equal(a->conns[i].in, b->conns[i].in);
        assert_int_equal(a->conns[i].out, b->conns[i].out);
        assert_true(a->conns[i].weight == b->conns[i].weight); /* bits, no arithmetic */
        assert_int_equal(a->conns[i].enabled, b->conns[i].enabled);
    }
}

static void test_record_genome_tables_round_trip(void **state)
{
    (void)state;
    const RecordGenomeNames *sets[2] = {&record_genome_names_ckpt, &record_genome_names_neat};
    const char *prefixes[2] = {"", "champion/"};
    Genome g[3];
    for (int i = 0; i < 3; i++)
        sample(&g[i], 10 + i);
    genome_add_node(&g[2], 9, NODE_HIDDEN, ACT_LINEAR); /* another shape */
    const Genome *gs[3] = {&g[0], &g[1], &g[2]};
    for (int s = 0; s < 2; s++) {
        Bundle b;
        bundle_init(&b);
        Status st;
        st_clear(&st);
        assert_int_equal(record_genomes_put(&b, sets[s], prefixes[s], gs, 3, &st), 0);
        assert_int_equal(b.count, RG_N);
        /* written in the set's order, under its names */
        char want[BUNDLE_NAME_MAX];
        snprintf(want, sizeof want, "%s%s", prefixes[s], sets[s]->name[sets[s]->order[0]]);
        assert_string_equal(b.arr[0].name, want);
        RecordGenomes t;
        assert_int_equal(record_genomes_open(&b, sets[s], prefixes[s], "t", &t, &st), 0);
        assert_int_equal(t.n, 3);
        assert_int_equal(record_genomes_find(&t, 12), 2);
        assert_int_equal(record_genomes_find(&t, 99), -1);
        for (int i = 0; i < 3; i++) {
            Genome r;
            genome_init(&r);
            assert_int_equal(record_genome_get(&t, (size_t)i, &r, &st), 0);
            assert_same_genome(&g[i], &r);
            genome_free(&r);
        }
        bundle_free(&b);
    }
    for (int i = 0; i < 3; i++)
        genome_free(&g[i]);
}

/* Tables of one genome whose node and connection columns the caller may
 * edit before reading genome 0 back. */
typedef struct Edit {
    int64_t node_id1;    /* node 1's id */
    int64_t conn0_out;   /* connection 0's target */
    uint8_t conn0_en;    /* connection 0's enabled byte */
    int64_t conn2_innov; /* connection 2's innovation */
} Edit;

static int read_edited(const Edit *e, Status *st)
{
    Genome g;
    sample(&g, 7);
    const Genome *gs[1] = {&g};
    Bundle b;
    bundle_init(&b);
    assert_int_equal(record_genomes_put(&b, &record_genome_names_ckpt, "", gs, 1, st), 0);
    for (int k = 0; k < b.count; k++) {
        BundleArray *a = &b.arr[k];
        if (!strcmp(a->name, SCHEMA_GT_NODE_ID))
            ((int64_t *)a->data)[1] = e->node_id1;
        if (!strcmp(a->name, SCHEMA_GT_CONN_OUT))
            ((int64_t *)a->data)[0] = e->conn0_out;
        if (!strcmp(a->name, SCHEMA_GT_CONN_ENABLED))
            ((uint8_t *)a->data)[0] = e->conn0_en;
        if (!strcmp(a->name, SCHEMA_GT_CONN_INNOV))
            ((int64_t *)a->data)[2] = e->conn2_innov;
    }
    RecordGenomes t;
    Genome r;
    genome_init(&r);
    int rc = record_genomes_open(&b, &record_genome_names_ckpt, "", "FILE: /population", &t, st);
    assert_int_equal(rc, 0);
    rc = record_genome_get(&t, 0, &r, st);
    if (rc)
        assert_int_equal(r.n_nodes, 0); /* left empty */
    genome_free(&r);
    genome_free(&g);
    bundle_free(&b);
    return rc;
}

static void test_record_tables_refuse_what_validate_refuses(void **state)
{
    (void)state;
    const Edit ok = {1, 3, 1, 3};
    struct {
        Edit e;
        const char *what;
    } bad[] = {
        {{0, 3, 1, 3}, "node id 0 appears twice"},
        {{1, 0, 1, 3}, "ends in an input"},
        {{1, 3, 2, 3}, "enabled 0 or 1"},
        {{1, 3, 1, 2}, "innovations ascending"},
        {{1, 42, 1, 3}, "missing node"},
    };
    Status st;
    st_clear(&st);
    assert_int_equal(read_edited(&ok, &st), 0);
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        st_clear(&st);
        assert_int_equal(read_edited(&bad[k].e, &st), ST_FORMAT);
        if (!strstr(st.msg, bad[k].what) || !strstr(st.msg, "FILE: /population: genome 7"))
            fail_msg("case %zu: '%s' lacks '%s' or the origin", k, st.msg, bad[k].what);
    }
    /* a cycle over enabled links: 3 -> 4 -> 3 */
    Genome g;
    sample(&g, 8);
    assert_true(genome_add_node(&g, 4, NODE_HIDDEN, ACT_SIGMOID) >= 0);
    assert_true(genome_add_conn(&g, 4, 3, 4, 1.0, 1) >= 0);
    assert_true(genome_add_conn(&g, 5, 4, 3, 1.0, 1) >= 0);
    const Genome *gs[1] = {&g};
    Bundle b;
    bundle_init(&b);
    assert_int_equal(record_genomes_put(&b, &record_genome_names_ckpt, "", gs, 1, &st), 0);
    RecordGenomes t;
    assert_int_equal(record_genomes_open(&b, &record_genome_names_ckpt, "", "C", &t, &st), 0);
    Genome r;
    genome_init(&r);
    assert_int_equal(record_genome_get(&t, 0, &r, &st), ST_FORMAT);
    assert_non_null(strstr(st.msg, "C: genome 8: expected a feed-forward genome, found a cycle"));
    /* the same genome straight through the validator, and through the wire */
    assert_int_equal(genome_validate(&g, "W", &st), ST_FORMAT);
    uint8_t *img = NULL;
    size_t len = 0;
    assert_int_equal(wire_genome_encode_alloc(&g, &img, &len, &st), 0);
    assert_int_equal(wire_genome_decode(&r, img, len, &st), ST_FORMAT);
    assert_non_null(strstr(st.msg, "cycle"));
    free(img);
    bundle_free(&b);
    genome_free(&g);
    /* offsets that do not span the tables */
    sample(&g, 9);
    bundle_init(&b);
    assert_int_equal(record_genomes_put(&b, &record_genome_names_ckpt, "", gs, 1, &st), 0);
    for (int k = 0; k < b.count; k++)
        if (!strcmp(b.arr[k].name, SCHEMA_GT_NODE_OFFSET))
            ((int64_t *)b.arr[k].data)[1] = 2;
    assert_int_equal(record_genomes_open(&b, &record_genome_names_ckpt, "", "O", &t, &st), ST_FORMAT);
    assert_non_null(strstr(st.msg, "O: genome tables"));
    bundle_free(&b);
    genome_free(&g);
}

/* Every byte of EvalResult but padding belongs to one column; the wire
 * image is the columns' bytes plus its 16-byte frame. */
static void test_record_result_columns_cover_every_field(void **state)
{
    (void)state;
    size_t bytes = 0;
    unsigned char seen[sizeof(EvalResult)] = {0};
    for (int c = 0; c < record_result_n_cols; c++) {
        const RecordCol *col = &record_result_cols[c];
        size_t w = record_type_bytes(col->type) * (size_t)record_col_count(col);
        assert_true(col->offset + w <= sizeof(EvalResult));
        for (size_t k = 0; k < w; k++) {
            assert_int_equal(seen[col->offset + k], 0);
            seen[col->offset + k] = 1;
        }
        bytes += w;
    }
    assert_int_equal(wire_result_size(), 16 + bytes);
    assert_true(wire_result_size() <= WIRE_RESULT_MAX);
    size_t hbytes = 0;
    for (int c = 0; c < record_history_n_cols; c++)
        hbytes += record_type_bytes(record_history_cols[c].type) *
                  (size_t)record_col_count(&record_history_cols[c]);
    assert_int_equal(hbytes, sizeof(RecordHistoryRow));
}

static void test_record_columns_round_trip(void **state)
{
    (void)state;
    EvalResult r[2];
    memset(r, 0, sizeof r);
    r[0] = (EvalResult){.flags = 5, .cells_larva = 12, .cells_adult = 30, .cells_added = 20,
                        .cells_removed = 2, .cells_created = 33, .fitness = 1.5, .d1 = 0.25,
                        .d2 = 9.0, .size_ratio = 2.5};
    for (int k = 0; k < 3; k++) { /* a life of 3 stages: the rest of each array stays 0 */
        r[0].stage_distance[k] = 0.5 + k;
        r[0].stage_cells[k] = 10 + k;
        r[0].stage_added[k] = 7 - k;
        r[0].stage_removed[k] = k;
        r[0].stage_flags[k] = 4u * (unsigned)k;
    }
    r[1] = r[0];
    r[1].d2 = 0.125;
    r[1].stage_distance[2] = 0.25;
    Bundle b;
    bundle_init(&b);
    Status st;
    st_clear(&st);
    assert_int_equal(record_cols_put(&b, record_result_cols, record_result_n_cols, REC_CKPT, r,
                                     sizeof r[0], 2, 3, &st), 0);
    const BundleArray *sd = bundle_get(&b, "stage_distance", BUNDLE_F64);
    assert_non_null(sd); /* genomes x stages, row-major */
    assert_int_equal(sd->cols, 3);
    assert_int_equal(sd->n, 6);
    assert_true(((const double *)sd->data)[5] == 0.25);
    EvalResult back[2];
    memset(back, 0, sizeof back);
    assert_int_equal(record_cols_get(&b, record_result_cols, record_result_n_cols, REC_CKPT, back,
                                     sizeof back[0], 2, 3, "P", &st), 0);
    assert_memory_equal(r, back, sizeof r);
    /* the file's stage count must be the run's */
    assert_int_equal(record_cols_get(&b, record_result_cols, record_result_n_cols, REC_CKPT, back,
                                     sizeof back[0], 2, 2, "P", &st), ST_FORMAT);
    assert_non_null(strstr(st.msg, "P/stage_distance: expected 2 x 2 float64 values (genomes or "
                                   "generations x stages), found another shape"));
    /* a negative distance is refused, naming the dataset and row */
    for (int k = 0; k < b.count; k++)
        if (!strcmp(b.arr[k].name, "d2"))
            ((double *)b.arr[k].data)[1] = -1.0;
        else if (!strcmp(b.arr[k].name, "stage_distance"))
            ((double *)b.arr[k].data)[4] = -2.0;
    assert_int_equal(record_cols_get(&b, record_result_cols, record_result_n_cols, REC_CKPT, back,
                                     sizeof back[0], 2, 3, "P", &st), ST_FORMAT);
    assert_non_null(strstr(st.msg, "P/d2[1] = -1: expected finite >= 0"));
    for (int k = 0; k < b.count; k++)
        if (!strcmp(b.arr[k].name, "d2"))
            ((double *)b.arr[k].data)[1] = 1.0;
    assert_int_equal(record_cols_get(&b, record_result_cols, record_result_n_cols, REC_CKPT, back,
                                     sizeof back[0], 2, 3, "P", &st), ST_FORMAT);
    assert_non_null(strstr(st.msg, "P/stage_distance[1][1] = -2: expected finite >= 0"));
    bundle_free(&b);
    /* history rows */
    RecordHistoryRow h[3];
    for (int i = 0; i < 3; i++)
        h[i] = (RecordHistoryRow){.generation = i, .n_species = 3 + i, .best_cells_added = 7,
                                  .best_fitness = 0.5 * i, .mean_size_ratio = 1.0 / 3.0,
                                  .best_stage_added = {1, 2, 3, 4, 5, 6, 7, 8 + i},
                                  .champion_step_error_stage = {0.5, -0.25}};
    bundle_init(&b);
    assert_int_equal(record_cols_put(&b, record_history_cols, record_history_n_cols, REC_CKPT, h,
                                     sizeof h[0], 3, RESULT_MAX_STAGES, &st), 0);
    assert_int_equal(b.count, record_history_n_cols);
    RecordHistoryRow hb[3];
    memset(hb, 0, sizeof hb);
    assert_int_equal(record_cols_get(&b, record_history_cols, record_history_n_cols, REC_CKPT, hb,
                                     sizeof hb[0], 3, RESULT_MAX_STAGES, "H", &st), 0);
    assert_memory_equal(h, hb, sizeof h);
    /* a short column */
    assert_int_equal(record_cols_get(&b, record_history_cols, record_history_n_cols, REC_CKPT, hb,
                                     sizeof hb[0], 4, RESULT_MAX_STAGES, "H", &st), ST_FORMAT);
    assert_non_null(strstr(st.msg, "H/generation: expected 4 int64 values, found another length"));
    bundle_free(&b);
}

static void test_record_parse_which(void **state)
{
    (void)state;
    int64_t id = 5;
    Status st;
    st_clear(&st);
    assert_int_equal(record_parse_which("best", &id, &st), 0);
    assert_int_equal(id, -1);
    assert_int_equal(record_parse_which("42", &id, &st), 0);
    assert_int_equal(id, 42);
    const char *bad[] = {"", "4x", "-1", "best2", "99999999999999999999"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        assert_int_equal(record_parse_which(bad[k], &id, &st), ST_USAGE);
        assert_non_null(strstr(st.msg, "expected 'best' or a genome id"));
    }
}

/* ---- tools/mm_schema.py ---------------------------------------------- */

static void py_str(FILE *f, const char *name, const char *v) { fprintf(f, "%s = \"%s\"\n", name, v); }

/* The checkpoint's columns of a table: 1-D ones (staged = 0) or the
 * per-stage 2-D ones (staged = 1). */
static void py_cols(FILE *f, const char *name, const RecordCol *cols, int n, int staged)
{
    fprintf(f, "%s = (\n", name);
    for (int c = 0; c < n; c++)
        if ((cols[c].flags & REC_CKPT) && !(cols[c].flags & REC_STAGES) == !staged)
            fprintf(f, "    \"%s\",\n", cols[c].name);
    fprintf(f, ")\n");
}

/* The text tools/mm_schema.py must hold. */
static void write_mirror(FILE *f)
{
    fprintf(f, "# SPDX-License-Identifier: GPL-3.0-or-later\n");
    fprintf(f, "\"\"\"mm_schema.py - the checkpoint's names for figures.py, mirrored from\n"
               "common/schema.h and the column tables of common/record.c.\n\n"
               "Generated: tests/test_record.c (test_record_python_mirror_agrees) fails when\n"
               "this file and the C names disagree and writes the file they imply to\n"
               "build/tests/mm_schema.py; copy that here rather than editing by hand.\n\"\"\"\n");
    py_str(f, "FORMAT", CKPT_FORMAT);
    fprintf(f, "FORMAT_VERSION = %d\n", CKPT_FORMAT_VERSION);
    py_str(f, "ATTR_FORMAT", SCHEMA_ATTR_FORMAT);
    py_str(f, "ATTR_FORMAT_VERSION", SCHEMA_ATTR_FORMAT_VERSION);
    py_str(f, "ATTR_CONFIG_HASH", SCHEMA_ATTR_CONFIG_HASH);
    py_str(f, "ATTR_CONFIG_TEXT", SCHEMA_ATTR_CONFIG_TEXT);
    py_str(f, "ATTR_CONFIG_RESOLVED", SCHEMA_ATTR_CONFIG_RESOLVED);
    py_str(f, "ATTR_GIT_REV", SCHEMA_ATTR_GIT_REV);
    py_str(f, "ATTR_GENERATION", SCHEMA_ATTR_GENERATION);
    py_str(f, "ATTR_SCENARIO", SCHEMA_ATTR_SCENARIO);
    py_str(f, "ATTR_STAGES", SCHEMA_ATTR_STAGES);
    py_str(f, "GROUP_NEAT", SCHEMA_GROUP_NEAT);
    py_str(f, "GROUP_POPULATION", SCHEMA_GROUP_POPULATION);
    py_str(f, "GROUP_CHAMPION", SCHEMA_GROUP_CHAMPION);
    py_str(f, "GROUP_HISTORY", SCHEMA_GROUP_HISTORY);
    py_str(f, "GROUP_HISTORY_CHAMPION", SCHEMA_GROUP_HISTORY_CHAMPION);
    py_str(f, "GROUP_HISTORY_PARETO", SCHEMA_GROUP_HISTORY_PARETO);
    py_str(f, "PARETO_GENERATION", SCHEMA_PARETO_GENERATION);
    py_str(f, "PARETO_STAGE_DISTANCE", SCHEMA_PARETO_STAGE_DISTANCE);
    py_str(f, "GROUP_NOVELTY", SCHEMA_GROUP_NOVELTY);
    py_str(f, "NOVELTY_BEHAVIOUR", SCHEMA_NOVELTY_BEHAVIOUR);
    py_str(f, "HISTORY_GENERATION", SCHEMA_HIST_GENERATION);
    fprintf(f, "GENOME_TABLES = (\n");
    for (int k = 0; k < RG_N; k++)
        fprintf(f, "    \"%s\",\n", record_genome_names_ckpt.name[record_genome_names_ckpt.order[k]]);
    fprintf(f, ")\n");
    fprintf(f, "# 1-D datasets: one value per genome (/population) or generation (/history)\n");
    py_cols(f, "RESULT_COLUMNS", record_result_cols, record_result_n_cols, 0);
    py_cols(f, "HISTORY_COLUMNS", record_history_cols, record_history_n_cols, 0);
    fprintf(f, "# 2-D datasets: rows x stages (the root attribute stages names them)\n");
    py_cols(f, "RESULT_STAGE_COLUMNS", record_result_cols, record_result_n_cols, 1);
    py_cols(f, "HISTORY_STAGE_COLUMNS", record_history_cols, record_history_n_cols, 1);
}

static char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    char *buf = malloc(1 << 16);
    *n = fread(buf, 1, (1 << 16) - 1, f);
    buf[*n] = 0;
    fclose(f);
    return buf;
}

static void test_record_python_mirror_agrees(void **state)
{
    (void)state;
    const char *build = getenv("MM_BUILD") ? getenv("MM_BUILD") : "build";
    char want_path[4096];
    snprintf(want_path, sizeof want_path, "%s/tests/mm_schema.py", build);
    FILE *f = fopen(want_path, "w");
    assert_non_null(f);
    write_mirror(f);
    assert_int_equal(fclose(f), 0);
    size_t nw = 0, nh = 0;
    char *want = slurp(want_path, &nw);
    char *have = slurp("tools/mm_schema.py", &nh); /* tests run from the source tree's top */
    assert_non_null(want);
    if (!have)
        fail_msg("tools/mm_schema.py: cannot read (run from the repository's top)");
    if (nw != nh || memcmp(want, have, nw) != 0)
        fail_msg("tools/mm_schema.py differs from the names in common/schema.h and "
                 "common/record.c: cp %s tools/mm_schema.py", want_path);
    free(want);
    free(have);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_record_genome_tables_round_trip),
        cmocka_unit_test(test_record_tables_refuse_what_validate_refuses),
        cmocka_unit_test(test_record_result_columns_cover_every_field),
        cmocka_unit_test(test_record_columns_round_trip),
        cmocka_unit_test(test_record_parse_which),
        cmocka_unit_test(test_record_python_mirror_agrees),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
