/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "wire.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/config.h"
#include "common/record.h"

#define GENOME_HEAD 32
#define NODE_BYTES 6
#define CONN_BYTES 25

/* ---- little-endian put/get: byte by byte, so host order never matters */
static void put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static void put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}
static void put_u64(uint8_t *p, uint64_t v)
{
    for (int i = 0; i < 8; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}
static void put_f64(uint8_t *p, double d)
{
    uint64_t v;
    memcpy(&v, &d, 8);
    put_u64(p, v);
}
static uint16_t get_u16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static uint32_t get_u32(const uint8_t *p)
{
    uint32_t v = 0;
    for (int i = 0; i < 4; i++)
        v |= (uint32_t)p[i] << (8 * i);
    return v;
}
static uint64_t get_u64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++)
        v |= (uint64_t)p[i] << (8 * i);
    return v;
}
static double get_f64(const uint8_t *p)
{
    uint64_t v = get_u64(p);
    double d;
    memcpy(&d, &v, 8);
    return d;
}

size_t wire_genome_size(const Genome *g)
{
    size_t nn = g->n_nodes > 0 ? (size_t)g->n_nodes : 0, nc = g->n_conns > 0 ? (size_t)g->n_conns : 0;
    return GENOME_HEAD + NODE_BYTES * nn + CONN_BYTES * nc + 8;
}

int wire_genome_encode(const Genome *g, uint8_t *buf, size_t cap, Status *st)
{
    if (g->n_nodes < 0 || g->n_conns < 0 || g->n_nodes > WIRE_MAX_NODES ||
        g->n_conns > WIRE_MAX_CONNS)
        return st_fail(st, ST_INVALID, "wire: genome %lld has %d nodes, %d links (limits %d, %d)",
                       (long long)g->id, g->n_nodes, g->n_conns, WIRE_MAX_NODES, WIRE_MAX_CONNS);
    size_t need = wire_genome_size(g);
    if (cap < need)
        return st_fail(st, ST_INVALID, "wire: genome %lld needs %zu bytes, buffer has %zu",
                       (long long)g->id, need, cap);
    uint8_t *p = buf;
    memcpy(p, "MMGN", 4);
    put_u16(p + 4, WIRE_GENOME_VERSION);
    put_u16(p + 6, 0);
    put_u64(p + 8, (uint64_t)g->id);
    put_u32(p + 16, (uint32_t)g->n_inputs);
    put_u32(p + 20, (uint32_t)g->n_outputs);
    put_u32(p + 24, (uint32_t)g->n_nodes);
    put_u32(p + 28, (uint32_t)g->n_conns);
    p += GENOME_HEAD;
    for (int i = 0; i < g->n_nodes; i++, p += NODE_BYTES) {
        put_u32(p, (uint32_t)g->nodes[i].id);
        p[4] = g->nodes[i].kind;
        p[5] = g->nodes[i].act;
    }
    for (int i = 0; i < g->n_conns; i++, p += CONN_BYTES) {
        const ConnGene *c = &g->conns[i];
        put_u64(p, (uint64_t)c->innov);
        put_u32(p + 8, (uint32_t)c->in);
        put_u32(p + 12, (uint32_t)c->out);
        put_f64(p + 16, c->weight);
        p[24] = c->enabled ? 1 : 0;
    }
    put_u64(p, cfg_fnv1a(buf, (size_t)(p - buf), CFG_FNV_OFFSET));
    return 0;
}

int wire_genome_encode_alloc(const Genome *g, uint8_t **buf, size_t *len, Status *st)
{
    size_t n = wire_genome_size(g);
    uint8_t *b = malloc(n);
    if (!b)
        return st_fail(st, ST_NOMEM, "wire: out of memory for a %zu-byte genome image", n);
    int rc = wire_genome_encode(g, b, n, st);
    if (rc) {
        free(b);
        return rc;
    }
    *buf = b;
    *len = n;
    return 0;
}

/* The node and link records at p into t, as they are: genome_validate
 * judges them. */
static void decode_genes(Genome *t, const uint8_t *p, int32_t nn, int32_t nc)
{
    for (int i = 0; i < nn; i++, p += NODE_BYTES) {
        NodeGene *n = &t->nodes[i];
        n->id = (int32_t)get_u32(p);
        n->kind = p[4];
        n->act = p[5];
    }
    for (int i = 0; i < nc; i++, p += CONN_BYTES) {
        ConnGene *c = &t->conns[i];
        c->innov = (int64_t)get_u64(p);
        c->in = (int32_t)get_u32(p + 8);
        c->out = (int32_t)get_u32(p + 12);
        c->weight = get_f64(p + 16);
        c->enabled = p[24];
    }
}

int wire_genome_decode(Genome *g, const uint8_t *buf, size_t len, Status *st)
{
    if (len < GENOME_HEAD + 8)
        return st_fail(st, ST_FORMAT, "wire: genome image of %zu bytes, need at least %d", len,
                       GENOME_HEAD + 8);
    if (memcmp(buf, "MMGN", 4) != 0)
        return st_fail(st, ST_FORMAT, "wire: not a genome image (magic %02x%02x%02x%02x)", buf[0],
                       buf[1], buf[2], buf[3]);
    if (get_u16(buf + 4) != WIRE_GENOME_VERSION || get_u16(buf + 6) != 0)
        return st_fail(st, ST_FORMAT, "wire: genome image version %u, expected %d",
                       get_u16(buf + 4), WIRE_GENOME_VERSION);
    int64_t id = (int64_t)get_u64(buf + 8);
    int32_t ni = (int32_t)get_u32(buf + 16), no = (int32_t)get_u32(buf + 20);
    int32_t nn = (int32_t)get_u32(buf + 24), nc = (int32_t)get_u32(buf + 28);
    if (nn < 0 || nc < 0 || nn > WIRE_MAX_NODES || nc > WIRE_MAX_CONNS)
        return st_fail(st, ST_FORMAT, "wire: genome image counts %d nodes, %d links (limits %d, %d)",
                       nn, nc, WIRE_MAX_NODES, WIRE_MAX_CONNS);
    uint64_t need = GENOME_HEAD + (uint64_t)NODE_BYTES * (uint64_t)nn +
                    (uint64_t)CONN_BYTES * (uint64_t)nc + 8;
    if (need != len)
        return st_fail(st, ST_FORMAT,
                       "wire: genome image of %zu bytes, its counts (%d nodes, %d links) need %llu",
                       len, nn, nc, (unsigned long long)need);
    uint64_t sum = get_u64(buf + len - 8);
    if (sum != cfg_fnv1a(buf, len - 8, CFG_FNV_OFFSET))
        return st_fail(st, ST_FORMAT, "wire: genome image checksum mismatch (corrupt)");
    if (ni < 1 || no < 1 || (int64_t)ni + no > nn)
        return st_fail(st, ST_FORMAT, "wire: genome image has %d inputs, %d outputs, %d nodes", ni,
                       no, nn);
    Genome t;
    genome_init(&t);
    t.nodes = malloc(((size_t)nn + 1) * sizeof *t.nodes);
    t.conns = malloc(((size_t)nc + 1) * sizeof *t.conns);
    if (!t.nodes || !t.conns) {
        genome_free(&t);
        return st_fail(st, ST_NOMEM, "wire: out of memory decoding %d nodes, %d links", nn, nc);
    }
    t.cap_nodes = nn + 1;
    t.cap_conns = nc + 1;
    decode_genes(&t, buf + GENOME_HEAD, nn, nc);
    t.id = id;
    t.n_inputs = ni;
    t.n_outputs = no;
    t.n_nodes = nn;
    t.n_conns = nc;
    int rc = genome_validate(&t, "wire", st);
    if (rc) {
        genome_free(&t);
        return rc;
    }
    genome_free(g);
    *g = t;
    return 0;
}

size_t wire_result_size(void)
{
    size_t n = 16; /* magic, version, checksum */
    for (int c = 0; c < record_result_n_cols; c++)
        n += record_type_bytes(record_result_cols[c].type) *
             (size_t)record_col_count(&record_result_cols[c]);
    return n;
}

void wire_result_encode(const EvalResult *r, uint8_t buf[WIRE_RESULT_MAX])
{
    uint8_t *p = buf;
    memcpy(p, "MMRS", 4);
    put_u16(p + 4, WIRE_RESULT_VERSION);
    put_u16(p + 6, 0);
    p += 8;
    for (int c = 0; c < record_result_n_cols; c++) {
        const RecordCol *col = &record_result_cols[c];
        size_t w = record_type_bytes(col->type);
        for (int k = 0; k < record_col_count(col); k++) {
            const uint8_t *f = (const uint8_t *)r + col->offset + (size_t)k * w;
            if (w == 4) {
                uint32_t v;
                memcpy(&v, f, 4);
                put_u32(p, v), p += 4;
            } else {
                uint64_t v;
                memcpy(&v, f, 8); /* int64 or the double's bits */
                put_u64(p, v), p += 8;
            }
        }
    }
    put_u64(p, cfg_fnv1a(buf, (size_t)(p - buf), CFG_FNV_OFFSET));
}

int wire_result_decode(EvalResult *r, const uint8_t *buf, size_t len, Status *st)
{
    if (len != wire_result_size())
        return st_fail(st, ST_FORMAT, "wire: result image of %zu bytes, expected %zu", len,
                       wire_result_size());
    if (memcmp(buf, "MMRS", 4) != 0)
        return st_fail(st, ST_FORMAT, "wire: not a result image");
    if (get_u16(buf + 4) != WIRE_RESULT_VERSION || get_u16(buf + 6) != 0)
        return st_fail(st, ST_FORMAT, "wire: result image version %u, expected %d",
                       get_u16(buf + 4), WIRE_RESULT_VERSION);
    if (get_u64(buf + len - 8) != cfg_fnv1a(buf, len - 8, CFG_FNV_OFFSET))
        return st_fail(st, ST_FORMAT, "wire: result image checksum mismatch (corrupt)");
    const uint8_t *p = buf + 8;
    EvalResult t;
    memset(&t, 0, sizeof t);
    for (int c = 0; c < record_result_n_cols; c++) {
        const RecordCol *col = &record_result_cols[c];
        size_t w = record_type_bytes(col->type);
        for (int k = 0; k < record_col_count(col); k++) {
            uint8_t *f = (uint8_t *)&t + col->offset + (size_t)k * w;
            if (w == 4) {
                uint32_t v = get_u32(p);
                memcpy(f, &v, 4), p += 4;
            } else {
                uint64_t v = get_u64(p);
                memcpy(f, &v, 8), p += 8;
            }
        }
    }
    *r = t;
    return 0;
}
