/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_innov.c - innovation records with an open-addressing hash index.
 * Split records of one pair are found by probing on: every record with
 * the same (kind, a, b) key sits on the probe sequence of that key, in
 * insertion order, so "the first one whose node g lacks" is well defined. */
#include "neat_innov.h"

#include <stdlib.h>
#include <string.h>

static uint64_t key_hash(int kind, int32_t a, int32_t b)
{
    uint64_t h = ((uint64_t)(uint32_t)a << 32) ^ (uint64_t)(uint32_t)b ^ ((uint64_t)kind << 63);
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    return h;
}

static void index_insert(NeatInnovDb *db, int rec)
{
    uint64_t mask = (uint64_t)db->hcap - 1;
    uint64_t h = key_hash(db->kind[rec], db->a[rec], db->b[rec]) & mask;
    while (db->slot[h])
        h = (h + 1) & mask;
    db->slot[h] = rec + 1;
}

static int rehash(NeatInnovDb *db, int hcap)
{
    int32_t *s = calloc((size_t)hcap, sizeof *s);
    if (!s)
        return -1;
    free(db->slot);
    db->slot = s;
    db->hcap = hcap;
    for (int i = 0; i < db->n; i++)
        index_insert(db, i);
    return 0;
}

int neat_innov_init(NeatInnovDb *db, int32_t next_node, int64_t next_innov)
{
    memset(db, 0, sizeof *db);
    db->next_node = next_node;
    db->next_innov = next_innov;
    return rehash(db, 64);
}

void neat_innov_clear(NeatInnovDb *db)
{
    db->n = 0;
    if (db->slot)
        memset(db->slot, 0, (size_t)db->hcap * sizeof *db->slot);
}

void neat_innov_free(NeatInnovDb *db)
{
    if (!db)
        return;
    free(db->kind);
    free(db->a);
    free(db->b);
    free(db->value);
    free(db->slot);
    memset(db, 0, sizeof *db);
}

static int grow(NeatInnovDb *db)
{
    if (db->n < db->cap)
        return 0;
    int cap = db->cap ? db->cap * 2 : 64;
    uint8_t *k = realloc(db->kind, (size_t)cap);
    if (!k)
        return -1;
    db->kind = k;
    int32_t *a = realloc(db->a, (size_t)cap * sizeof *a);
    if (!a)
        return -1;
    db->a = a;
    int32_t *b = realloc(db->b, (size_t)cap * sizeof *b);
    if (!b)
        return -1;
    db->b = b;
    int64_t *v = realloc(db->value, (size_t)cap * sizeof *v);
    if (!v)
        return -1;
    db->value = v;
    db->cap = cap;
    return 0;
}

int neat_innov_append(NeatInnovDb *db, int kind, int32_t a, int32_t b, int64_t value)
{
    if (grow(db) < 0)
        return -1;
    if (2 * (db->n + 1) >= db->hcap && rehash(db, db->hcap * 2) < 0)
        return -1;
    int r = db->n++;
    db->kind[r] = (uint8_t)kind;
    db->a[r] = a;
    db->b[r] = b;
    db->value[r] = value;
    index_insert(db, r);
    return 0;
}

int64_t neat_innov_link(NeatInnovDb *db, int32_t in, int32_t out)
{
    uint64_t mask = (uint64_t)db->hcap - 1;
    for (uint64_t h = key_hash(NEAT_INNOV_LINK, in, out) & mask; db->slot[h]; h = (h + 1) & mask) {
        int r = db->slot[h] - 1;
        if (db->kind[r] == NEAT_INNOV_LINK && db->a[r] == in && db->b[r] == out)
            return db->value[r];
    }
    int64_t v = db->next_innov;
    if (neat_innov_append(db, NEAT_INNOV_LINK, in, out, v) < 0)
        return -1;
    db->next_innov++;
    return v;
}

int32_t neat_innov_split(NeatInnovDb *db, const Genome *g, int32_t in, int32_t out)
{
    uint64_t mask = (uint64_t)db->hcap - 1;
    for (uint64_t h = key_hash(NEAT_INNOV_SPLIT, in, out) & mask; db->slot[h]; h = (h + 1) & mask) {
        int r = db->slot[h] - 1;
        if (db->kind[r] == NEAT_INNOV_SPLIT && db->a[r] == in && db->b[r] == out &&
            genome_node_index(g, (int32_t)db->value[r]) < 0)
            return (int32_t)db->value[r];
    }
    int32_t v = db->next_node;
    if (neat_innov_append(db, NEAT_INNOV_SPLIT, in, out, v) < 0)
        return -1;
    db->next_node++;
    return v;
}
