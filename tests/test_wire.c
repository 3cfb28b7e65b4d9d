/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_wire.c - the genome and result codecs: exact round trips, and
 * refusal of every truncation, every single-byte change, absurd counts and
 * well-checksummed but malformed images. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "common/config.h"
#include "common/farm_msg.h"
#include "common/genome.h"
#include "common/rng.h"
#include "common/wire.h"

static void sample_genome(Genome *g)
{
    genome_init(g);
    assert_int_equal(genome_make_io(g, 6, 7, 1, ACT_SIGNED_SIGMOID), 0);
    g->id = -1234567890123LL;
    assert_true(genome_add_node(g, 40, NODE_HIDDEN, ACT_SIGMOID) >= 0);
    assert_true(genome_add_node(g, 41, NODE_HIDDEN, ACT_SIGNED_SIGMOID) >= 0);
    assert_true(genome_add_conn(g, 5, 0, 40, -0.0, 1) >= 0);
    assert_true(genome_add_conn(g, 9, 40, 8, 1.0 / 3.0, 0) >= 0);
    assert_true(genome_add_conn(g, 1LL << 40, 3, 41, -7.99999, 1) >= 0);
    assert_true(genome_add_conn(g, 2, 41, 12, 5e-310, 1) >= 0); /* subnormal */
}

/* g = the sample, h empty, buf/len = g's image (caller frees all three). */
static void encode_sample(Genome *g, Genome *h, uint8_t **buf, size_t *len)
{
    sample_genome(g);
    genome_init(h);
    assert_int_equal(wire_genome_encode_alloc(g, buf, len, NULL), 0);
}

static void assert_genomes_equal(const Genome *a, const Genome *b)
{
    assert_int_equal(a->id, b->id);
    assert_int_equal(a->n_inputs, b->n_inputs);
    assert_int_equal(a->n_outputs, b->n_outputs);
    assert_int_equal(a->n_nodes, b->n_nodes);
    assert_int_equal(a->n_conns, b->n_conns);
    for (int i = 0; i < a->n_nodes; i++) {
        assert_int_equal(a->nodes[i].id, b->nodes[i].id);
        assert_int_equal(a->nodes[i].kind, b->nodes[i].kind);
        assert_int_equal(a->nodes[i].act, b->nodes[i].act);
    }
    for (int i = 0; i < a->n_conns; i++) {
        assert_int_equal(a->conns[i].innov, b->conns[i].innov);
        assert_int_equal(a->conns[i].in, b->conns[i].in);
        assert_int_equal(a->conns[i].out, b->conns[i].out);
        /* bit patterns, so -0.0 and subnormals survive */
        assert_memory_equal(&a->conns[i].weight, &b->conns[i].weight, sizeof(double));
        assert_int_equal(a->conns[i].enabled, b->conns[i].enabled);
    }
}

static void test_wire_genome_round_trip(void **state)
{
    (void)state;
    Genome g, h;
    uint8_t *buf;
    size_t len;
    encode_sample(&g, &h, &buf, &len);
    assert_int_equal(len, 40 + 6 * 15 + 25 * 4);
    assert_int_equal(wire_genome_decode(&h, buf, len, NULL), 0);
    assert_genomes_equal(&g, &h);
    /* little-endian on the wire whatever the host: id's low byte first */
    assert_int_equal(buf[8], (uint8_t)(g.id & 0xff));
    /* a second decode into a used genome replaces it */
    assert_int_equal(wire_genome_decode(&h, buf, len, NULL), 0);
    assert_genomes_equal(&g, &h);
    uint8_t small[16];
    Status st;
    assert_int_equal(wire_genome_encode(&g, small, sizeof small, &st), ST_INVALID);
    free(buf);
    genome_free(&g);
    genome_free(&h);
}

static void test_wire_genome_truncation_at_every_length_refused(void **state)
{
    (void)state;
    Genome g, h;
    sample_genome(&g);
    sample_genome(&h);
    h.id = 77;
    uint8_t *buf;
    size_t len;
    assert_int_equal(wire_genome_encode_alloc(&g, &buf, &len, NULL), 0);
    for (size_t n = 0; n < len; n++) {
        /* a fresh heap copy of exactly n bytes, so ASan sees any read past */
        uint8_t *cut = malloc(n ? n : 1);
        memcpy(cut, buf, n);
        Status st;
        st_clear(&st);
        assert_int_equal(wire_genome_decode(&h, cut, n, &st), ST_FORMAT);
        assert_true(st.msg[0] != 0);
        assert_int_equal(h.id, 77); /* untouched */
        free(cut);
    }
    /* a longer buffer is refused too */
    uint8_t *longer = calloc(len + 1, 1);
    memcpy(longer, buf, len);
    assert_int_equal(wire_genome_decode(&h, longer, len + 1, NULL), ST_FORMAT);
    free(longer);
    free(buf);
    genome_free(&g);
    genome_free(&h);
}

static void test_wire_genome_every_flipped_byte_refused(void **state)
{
    (void)state;
    Genome g, h;
    uint8_t *buf;
    size_t len;
    encode_sample(&g, &h, &buf, &len);
    for (size_t i = 0; i < len; i++)
        for (int bit = 0; bit < 8; bit++) {
            buf[i] ^= (uint8_t)(1u << bit);
            assert_int_equal(wire_genome_decode(&h, buf, len, NULL), ST_FORMAT);
            buf[i] ^= (uint8_t)(1u << bit);
        }
    assert_int_equal(h.n_nodes, 0);
    assert_int_equal(wire_genome_decode(&h, buf, len, NULL), 0);
    free(buf);
    genome_free(&g);
    genome_free(&h);
}

/* Re-seals a hand-edited image with a valid checksum, so the structural
 * checks behind the checksum are exercised. */
static void reseal(uint8_t *buf, size_t len)
{
    uint64_t h = cfg_fnv1a(buf, len - 8, CFG_FNV_OFFSET);
    for (int i = 0; i < 8; i++)
        buf[len - 8 + i] = (uint8_t)(h >> (8 * i));
}

static void put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}

static void test_wire_genome_absurd_and_malformed_refused(void **state)
{
    (void)state;
    Genome g, h;
    uint8_t *buf;
    size_t len;
    encode_sample(&g, &h, &buf, &len);
    uint8_t *w = malloc(len);
    struct {
        size_t off;
        uint32_t val;
        const char *what;
    } edits[] = {
        {24, 0x7fffffffu, "counts"},   /* n_nodes absurd */
        {28, 0xffffffffu, "counts"},   /* n_conns negative */
        {24, 16, "need"},              /* one node more than the bytes hold */
        {16, 0, "inputs"},             /* no inputs */
        {16, 14, "inputs"},            /* inputs + outputs > nodes */
        {4, 2, "version"},             /* future version */
        {32 + 6 * 13 + 4, 7, "kind"},  /* hidden node 40 claims kind 7 */
        {32 + 6 * 1 + 4, NODE_OUTPUT, "kind"}, /* an input marked output */
        {32 + 6 * 13, 41, "twice"},    /* duplicate node id */
    };
    for (size_t k = 0; k < sizeof edits / sizeof edits[0]; k++) {
        memcpy(w, buf, len);
        if (edits[k].off == 4 || (edits[k].off >= 32 && (edits[k].off - 32) % 6 == 4)) {
            w[edits[k].off] = (uint8_t)edits[k].val;
        } else {
            put32(w + edits[k].off, edits[k].val);
        }
        reseal(w, len);
        Status st;
        st_clear(&st);
        assert_int_equal(wire_genome_decode(&h, w, len, &st), ST_FORMAT);
        if (!strstr(st.msg, edits[k].what))
            fail_msg("edit %zu: message '%s' lacks '%s'", k, st.msg, edits[k].what);
    }
    /* link edits: conns start after the 15 nodes */
    size_t c0 = 32 + 6 * 15;
    memcpy(w, buf, len);
    put32(w + c0 + 8, 999); /* link from a missing node */
    reseal(w, len);
    assert_int_equal(wire_genome_decode(&h, w, len, NULL), ST_FORMAT);
    memcpy(w, buf, len);
    w[c0 + 24] = 2; /* enabled byte not 0/1 */
    reseal(w, len);
    assert_int_equal(wire_genome_decode(&h, w, len, NULL), ST_FORMAT);
    memcpy(w, buf, len);
    double nan = NAN;
    memcpy(w + c0 + 16, &nan, 8); /* host order is fine: any NaN pattern */
    reseal(w, len);
    assert_int_equal(wire_genome_decode(&h, w, len, NULL), ST_FORMAT);
    memcpy(w, buf, len);
    memcpy(w + c0, w + c0 + 25, 8); /* two links with the same innovation */
    reseal(w, len);
    assert_int_equal(wire_genome_decode(&h, w, len, NULL), ST_FORMAT);
    assert_int_equal(h.n_nodes, 0); /* never half-loaded */
    /* random garbage of random lengths: refused, no crash */
    Rng r;
    rng_stream(&r, 3, 0, 0, RNG_PURPOSE_TEST);
    for (int t = 0; t < 2000; t++) {
        size_t n = (size_t)rng_below(&r, 300);
        uint8_t *junk = malloc(n ? n : 1);
        for (size_t i = 0; i < n; i++)
            junk[i] = (uint8_t)rng_next(&r);
        if (n >= 4 && (t & 1))
            memcpy(junk, "MMGN", 4);
        assert_int_equal(wire_genome_decode(&h, junk, n, NULL), ST_FORMAT);
        free(junk);
    }
    free(w);
    free(buf);
    genome_free(&g);
    genome_free(&h);
}

static void test_wire_result_round_trip_and_refusals(void **state)
{
    (void)state;
    EvalResult r = {.genome_id = 1LL << 50,
                    .generation = 1999,
                    .flags = EVAL_FLAG_CELL_LIMIT | EVAL_FLAG_INVALID_ADULT,
                    .d1 = 12.5,
                    .d2 = -0.0,
                    .fitness = 1.0 / 7.0,
                    .cells_larva = 31,
                    .cells_adult = 256,
                    .cells_added = 300,
                    .cells_removed = 75,
                    .cells_created = 1100,
                    .masses_larva = 29,
                    .masses_adult = 250,
                    .size_ratio = 256.0 / 31.0,
                    .sim_seconds = 20.0,
                    .cpu_seconds = 0.031,
                    .n_stages = RESULT_MAX_STAGES},
                s;
    for (int k = 0; k < RESULT_MAX_STAGES; k++) { /* every stage travels, the last one too */
        r.stage_distance[k] = 0.5 * k + 1.0 / 3.0;
        r.stage_cells[k] = 10 * k + 1;
        r.stage_added[k] = -k;
        r.stage_removed[k] = 1000 + k;
        r.stage_masses[k] = 7 * k;
        r.stage_flags[k] = 1u << k;
    }
    uint8_t buf[WIRE_RESULT_MAX];
    const size_t len = wire_result_size();
    wire_result_encode(&r, buf);
    memset(&s, 0, sizeof s);
    assert_int_equal(wire_result_decode(&s, buf, len, NULL), 0);
    /* every field, compared field by field (padding is not data) */
    assert_int_equal(s.genome_id, r.genome_id);
    assert_int_equal(s.generation, r.generation);
    assert_int_equal(s.flags, r.flags);
    assert_memory_equal(&s.d1, &r.d1, 8);
    assert_memory_equal(&s.d2, &r.d2, 8);
    assert_memory_equal(&s.fitness, &r.fitness, 8);
    assert_int_equal(s.cells_larva, r.cells_larva);
    assert_int_equal(s.cells_adult, r.cells_adult);
    assert_int_equal(s.cells_added, r.cells_added);
    assert_int_equal(s.cells_removed, r.cells_removed);
    assert_int_equal(s.cells_created, r.cells_created);
    assert_int_equal(s.masses_larva, r.masses_larva);
    assert_int_equal(s.masses_adult, r.masses_adult);
    assert_memory_equal(&s.size_ratio, &r.size_ratio, 8);
    assert_memory_equal(&s.sim_seconds, &r.sim_seconds, 8);
    assert_memory_equal(&s.cpu_seconds, &r.cpu_seconds, 8);
    assert_int_equal(s.n_stages, r.n_stages);
    assert_memory_equal(s.stage_distance, r.stage_distance, sizeof r.stage_distance);
    assert_memory_equal(s.stage_cells, r.stage_cells, sizeof r.stage_cells);
    assert_memory_equal(s.stage_added, r.stage_added, sizeof r.stage_added);
    assert_memory_equal(s.stage_removed, r.stage_removed, sizeof r.stage_removed);
    assert_memory_equal(s.stage_masses, r.stage_masses, sizeof r.stage_masses);
    assert_memory_equal(s.stage_flags, r.stage_flags, sizeof r.stage_flags);
    for (size_t n = 0; n < len; n++)
        assert_int_equal(wire_result_decode(&s, buf, n, NULL), ST_FORMAT);
    for (size_t i = 0; i < len; i++) {
        buf[i] ^= 0x10;
        EvalResult keep = s;
        assert_int_equal(wire_result_decode(&s, buf, len, NULL), ST_FORMAT);
        assert_memory_equal(&keep, &s, sizeof s);
        buf[i] ^= 0x10;
    }
}

/* The task header: generation and kind; kind 0 (evaluate) keeps the
 * bytes the header had before kinds existed; an unknown kind is refused
 * on both sides. */
static void test_wire_task_message_kinds(void **state)
{
    (void)state;
    Genome g, h;
    uint8_t *img;
    size_t ilen;
    encode_sample(&g, &h, &img, &ilen);
    free(img);
    uint8_t *buf = NULL;
    size_t cap = 0, len = 0;
    Status st;
    st_clear(&st);
    assert_int_equal(farm_msg_task_encode(&g, 0x01020304, FARM_TASK_EVAL, &buf, &cap, &len, &st), 0);
    const uint8_t head[8] = {4, 3, 2, 1, 0, 0, 0, 0};
    assert_memory_equal(buf, head, 8);
    int32_t gen = 0;
    uint32_t kind = 9;
    assert_int_equal(farm_msg_task_decode(buf, len, &gen, &kind, &h, &st), 0);
    assert_int_equal(gen, 0x01020304);
    assert_int_equal(kind, FARM_TASK_EVAL);
    assert_int_equal(h.id, g.id);
    buf[4] = FARM_TASK_N;
    assert_int_equal(farm_msg_task_decode(buf, len, &gen, &kind, &h, &st), ST_FORMAT);
    assert_non_null(strstr(st.msg, "kind"));
    assert_int_equal(farm_msg_task_encode(&g, 1, FARM_TASK_N, &buf, &cap, &len, &st), ST_INVALID);
    free(buf);
    genome_free(&g);
    genome_free(&h);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wire_genome_round_trip),
        cmocka_unit_test(test_wire_genome_truncation_at_every_length_refused),
        cmocka_unit_test(test_wire_genome_every_flipped_byte_refused),
        cmocka_unit_test(test_wire_genome_absurd_and_malformed_refused),
        cmocka_unit_test(test_wire_result_round_trip_and_refusals),
        cmocka_unit_test(test_wire_task_message_kinds),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
