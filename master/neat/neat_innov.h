/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_innov.h - the run's innovation database (MultiNEAT's
 * InnovationsForever: never cleared within a run, saved in checkpoints;
 * with [neat] innovations_forever off it is cleared every generation, as
 * NEAT 2002 did).
 *
 * Two kinds of record:
 *   link  (in, out)        -> innovation number of the connection in -> out
 *   split (in, out) #k     -> hidden node id made by the k-th distinct split
 *                             of a link in -> out (a genome that already
 *                             holds that node gets the next record)
 * The links of a split (in -> node, node -> out) are ordinary link records,
 * so a later add-link of the same pair reuses their numbers. Lookups are
 * O(1) through a hash index rebuilt from the record arrays. */
#ifndef MM_NEAT_INNOV_H
#define MM_NEAT_INNOV_H

#include <stdint.h>

#include "common/genome.h"

enum { NEAT_INNOV_LINK = 0, NEAT_INNOV_SPLIT = 1 };

typedef struct NeatInnovDb {
    int64_t next_innov;  /* next connection innovation number */
    int32_t next_node;   /* next hidden node id */
    int n, cap;          /* records */
    uint8_t *kind;       /* NEAT_INNOV_* */
    int32_t *a, *b;      /* in, out node ids */
    int64_t *value;      /* link: innovation; split: node id */
    int hcap;            /* hash slots (power of two, > 2 n) */
    int32_t *slot;       /* record index + 1, 0 = empty */
} NeatInnovDb;

/* Empty database whose next numbers are next_node / next_innov. Returns 0
 * or -1 on allocation failure. */
int neat_innov_init(NeatInnovDb *db, int32_t next_node, int64_t next_innov);
/* Forgets every record but keeps next_node / next_innov, so later
 * structural mutations get fresh numbers (NEAT 2002 keeps innovations for
 * one generation only). Cannot fail. */
void neat_innov_clear(NeatInnovDb *db);
/* Accepts NULL and zeroed dbs. */
void neat_innov_free(NeatInnovDb *db);
/* Appends a record as is (import); rebuilds nothing else. Returns 0/-1. */
int neat_innov_append(NeatInnovDb *db, int kind, int32_t a, int32_t b, int64_t value);
/* Innovation of link in -> out, allocating one when new; -1 on allocation
 * failure. */
int64_t neat_innov_link(NeatInnovDb *db, int32_t in, int32_t out);
/* Node id for splitting in -> out in genome g: the first split record of
 * that pair whose node g does not hold, else a new record. -1 on
 * allocation failure. */
int32_t neat_innov_split(NeatInnovDb *db, const Genome *g, int32_t in, int32_t out);

#endif
