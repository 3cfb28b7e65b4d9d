/* SPDX-License-Identifier: GPL-3.0-or-later */
/* genome.h - the one genome representation, shared by NEAT (master/neat),
 * the GRN phenotype (common/net), the wire codec (common/wire), checkpoints
 * and development.
 *
 * Node genes: inputs first (ids 0 .. n_inputs-1; the bias is an input of
 * kind NODE_BIAS), then outputs (ids n_inputs .. n_inputs+n_outputs-1),
 * then hidden nodes in the order they were added. Node ids are stable
 * across a run (a hidden node created by splitting the same connection
 * innovation gets the same id; see master/neat). Connection genes carry
 * innovation numbers; they are kept sorted by innovation.
 *
 * Ownership: a Genome owns its arrays; genome_free() releases them.
 * All functions accept genomes built by hand as well as by NEAT. */
#ifndef MM_GENOME_H
#define MM_GENOME_H

#include <stddef.h>
#include <stdint.h>

#include "common/status.h"

typedef enum NodeKind { NODE_INPUT = 0, NODE_BIAS = 1, NODE_HIDDEN = 2, NODE_OUTPUT = 3 } NodeKind;

typedef enum Activation {
    ACT_SIGMOID = 0,        /* 1 / (1 + exp(-slope x)), range (0, 1) */
    ACT_SIGNED_SIGMOID = 1, /* 2 / (1 + exp(-slope x)) - 1, range (-1, 1) */
    ACT_LINEAR = 2          /* x (inputs) */
} Activation;

typedef struct NodeGene {
    int32_t id;
    uint8_t kind; /* NodeKind */
    uint8_t act;  /* Activation */
} NodeGene;

typedef struct ConnGene {
    int64_t innov;
    int32_t in, out; /* node ids */
    double weight;
    uint8_t enabled;
} ConnGene;

typedef struct Genome {
    int64_t id; /* unique within a run; NEAT assigns it */
    int32_t n_inputs, n_outputs;
    int32_t n_nodes, n_conns;
    int32_t cap_nodes, cap_conns;
    NodeGene *nodes;
    ConnGene *conns;
} Genome;

/* Zeroes g (no allocation). Cannot fail. */
void genome_init(Genome *g);
/* Releases g's arrays and zeroes it. Accepts NULL. */
void genome_free(Genome *g);
/* Makes g an empty genome with n_inputs inputs (input 0 is the bias when
 * bias_first is nonzero) and n_outputs outputs of activation out_act, no
 * connections. Returns 0, or -1 when allocation fails (g left empty). */
int genome_make_io(Genome *g, int n_inputs, int n_outputs, int bias_first, Activation out_act);
/* Deep copy src into dst (dst's old arrays are reused or freed).
 * Returns 0 or -1 on allocation failure (dst unchanged then). */
int genome_copy(Genome *dst, const Genome *src);
/* Appends a node gene; returns its index or -1 on allocation failure. */
int genome_add_node(Genome *g, int32_t id, NodeKind kind, Activation act);
/* Inserts a connection gene keeping conns sorted by innovation; returns
 * its index or -1 on allocation failure. Does not check for duplicates. */
int genome_add_conn(Genome *g, int64_t innov, int32_t in, int32_t out, double weight,
                    int enabled);
/* Index of the node with this id, or -1. O(n_nodes). */
int genome_node_index(const Genome *g, int32_t id);
/* Index of the connection with this innovation, or -1 (binary search). */
int genome_conn_index(const Genome *g, int64_t innov);
/* Index of an existing connection in -> out (enabled or not), or -1. */
int genome_find_link(const Genome *g, int32_t in, int32_t out);
/* Nonzero when the enabled connections contain a directed cycle (or a
 * connection names a node that does not exist). O(nodes + conns). */
int genome_has_cycle(const Genome *g);
/* Nonzero when adding in -> out to g's enabled links would close a cycle
 * (including in == out). */
int genome_link_would_cycle(const Genome *g, int32_t in, int32_t out);
/* Limits every reader enforces (genome files, checkpoints, the wire). */
#define GENOME_MAX_NODES 100000
#define GENOME_MAX_CONNS 1000000

/* The one check every reader of an untrusted genome calls (the wire,
 * genome files, checkpoint tables, the NEAT state, render): at least one
 * input and one output; at most GENOME_MAX_NODES nodes and
 * GENOME_MAX_CONNS connections; nodes in place (n_inputs inputs or bias,
 * n_outputs outputs, then hidden nodes), known activations, ids >= 0 and
 * unique; connections with innovations >= 0 and strictly increasing,
 * naming existing nodes, not ending in an input, finite weights, enabled
 * 0 or 1; no cycle over the enabled connections. Returns 0, ST_FORMAT
 * with one line "ORIGIN: genome ID: what, found what" (origin names the
 * file or group), or ST_NOMEM. Does not change g. */
int genome_validate(const Genome *g, const char *origin, Status *st);
/* Number of hidden nodes / enabled connections. */
int genome_count_hidden(const Genome *g);
int genome_count_enabled(const Genome *g);

#endif
