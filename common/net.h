/* SPDX-License-Identifier: GPL-3.0-or-later */
/* net.h - the feed-forward phenotype of a Genome (the GRN of development,
 * and NEAT's test networks).
 *
 * net_build orders the non-input nodes topologically over the enabled
 * connections; one pass in that order gives every node the value the
 * paper's "propagate as many times as the longest input->output path"
 * reaches (MultiNEAT's Activate() repeated depth times from zero state):
 * in a DAG a node's value is final once all its sources are, which takes
 * exactly its depth in synchronous passes. (A hidden node without incoming
 * links holds f(0) and needs one pass of its own, so such a genome needs
 * one pass more than its longest path; the one pass here is the fixed
 * point either way.) Incoming sums run over the
 * node's enabled connections in the genome's (innovation) order, so the
 * result is also bit-identical to that repeated synchronous propagation.
 *
 * Activation per node gene `act`, with slope a:
 *   ACT_SIGMOID         1 / (1 + exp(-a x))          range (0, 1)
 *   ACT_SIGNED_SIGMOID  2 / (1 + exp(-a x)) - 1      range (-1, 1)
 *   ACT_LINEAR          x
 * Inputs (the bias included) are taken as given: the caller writes 1 into
 * a bias slot. A node without incoming links sums to 0.
 *
 * Batch layout: in[c * n_inputs + i], out[c * n_outputs + j] for cells
 * c < n. Values are held node-major inside (val[node * cap + c]) so the
 * inner loop runs over cells. No allocation after net_build.
 * Non-finite inputs or weights propagate (the caller checks outputs). */
#ifndef MM_NET_H
#define MM_NET_H

#include <stdint.h>

#include "common/genome.h"
#include "common/status.h"

typedef struct Net {
    int n_inputs, n_outputs;
    int n_nodes;   /* all nodes; slots 0..n_inputs-1 are the inputs */
    int n_eval;    /* non-input nodes, evaluated in order[] */
    int depth;     /* longest path (links) ending in an output, 0 without links */
    int cap;       /* batch capacity (cells per call) */
    double slope;
    int32_t *order;    /* n_eval node slots in topological order */
    uint8_t *act;      /* per slot */
    int32_t *in_start; /* per eval position: CSR of incoming links, n_eval + 1 */
    int32_t *in_src;   /* source slot per link */
    double *in_w;      /* weight per link */
    int32_t *out_slot; /* slot of output j */
    double *val;       /* n_nodes * cap scratch */
    uint8_t *need;     /* per slot: feeds an output of need_for (net_eval_batch_some) */
    uint64_t need_for; /* the outputs need was worked out for (0: not yet) */
} Net;

/* Builds net from g (copied: g may change or go afterwards). cap = most
 * cells per net_eval_batch call (>= 1). Fails with ST_INVALID when g has
 * a cycle over enabled links, a link naming a missing node or ending in
 * an input, or no inputs/outputs; ST_NOMEM on allocation failure. net is
 * left empty (net_free-able) on failure. */
int net_build(Net *net, const Genome *g, double slope, int cap, Status *st);
/* Releases net's arrays and zeroes it. Accepts NULL. */
void net_free(Net *net);
/* Evaluates n <= cap input vectors (layout above). Cannot fail. */
void net_eval_batch(Net *net, int n, const double *in, double *out);
/* net_eval_batch for the outputs j with bit j of want set (n_outputs <=
 * 64; more: all of them): only the nodes they depend on are evaluated,
 * in the same order, so those outputs have the same bits as
 * net_eval_batch's; the others are 0. Cannot fail. */
void net_eval_batch_some(Net *net, int n, const double *in, double *out, uint64_t want);
/* One input vector. Cannot fail. */
void net_eval(Net *net, const double *in, double *out);
/* The activation function itself (exposed for tests). */
double net_activate(int act, double slope, double x);

#endif
