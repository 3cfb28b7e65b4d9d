/* SPDX-License-Identifier: GPL-3.0-or-later */
/* record.h - the record layer: how genomes, evaluation results and history
 * rows become named flat arrays (common/bundle.h, so HDF5 datasets through
 * common/ckpt) and back, with the checks an untrusted file needs. Every
 * name comes from common/schema.h or from the column tables below.
 *
 * Genome tables: n genomes as eleven 1-D arrays (schema.h "genome
 * tables"): genome i's nodes are the node columns' rows
 * [node_offset[i], node_offset[i+1]), its connections likewise. The same
 * codec writes the checkpoint's /population, /champion and
 * /history/champion tables and the NEAT state's (other names, other
 * order: a RecordGenomeNames says which); every genome read back passes
 * genome_validate (common/genome.h).
 *
 * Column tables (RecordCol): one row struct, one table of (name, C type,
 * offsetof, flags, doc), as CfgKey drives the config. The table order is
 * the order of the datasets in the file (and of the wire image for
 * EvalResult): adding a field to EvalResult or to RecordHistoryRow and one
 * line to its table is the whole change for the wire, the checkpoint,
 * resume and tools/mm_schema.py's test.
 *
 * Failure contract: 0, ST_NOMEM, ST_INVALID (a bundle full or a name
 * taken: a programming error) or ST_FORMAT with one line naming the origin
 * (a file and group) and the dataset. Not collective. */
#ifndef MM_RECORD_H
#define MM_RECORD_H

#include <stddef.h>
#include <stdint.h>

#include "common/bundle.h"
#include "common/genome.h"
#include "common/result.h"
#include "common/status.h"

/* ---- genome tables ---------------------------------------------------- */

typedef enum RecordGenomeField {
    RG_GENOME_ID, RG_NODE_OFFSET, RG_CONN_OFFSET, RG_NODE_ID, RG_NODE_KIND, RG_NODE_ACT,
    RG_CONN_INNOV, RG_CONN_IN, RG_CONN_OUT, RG_CONN_WEIGHT, RG_CONN_ENABLED, RG_N
} RecordGenomeField;

/* The dataset name of each field, and the order they are written in. */
typedef struct RecordGenomeNames {
    const char *name[RG_N];
    RecordGenomeField order[RG_N];
} RecordGenomeNames;

/* /population, /champion, /history/champion (schema.h SCHEMA_GT_*). */
extern const RecordGenomeNames record_genome_names_ckpt;
/* /neat (schema.h SCHEMA_NEAT_*). */
extern const RecordGenomeNames record_genome_names_neat;

/* Appends the tables of gs[0..n) under prefix ("" or "champion/") to b. */
int record_genomes_put(Bundle *b, const RecordGenomeNames *names, const char *prefix,
                       const Genome *const *gs, int n, Status *st);

/* A checked view of the tables in a bundle (borrowed: the bundle must
 * outlive it). origin names them in messages ("FILE: /population"). */
typedef struct RecordGenomes {
    size_t n, n_nodes, n_conns; /* genomes, node rows, connection rows */
    const int64_t *gid, *noff, *coff, *nid, *innov, *cin, *cout;
    const uint8_t *kind, *act, *enabled;
    const double *weight;
    char origin[4400];
} RecordGenomes;

/* Finds the tables under prefix and checks their shape: every dataset
 * present with its type, the node and connection columns of one length
 * each, offsets ascending from 0 to those lengths. ST_FORMAT otherwise. */
int record_genomes_open(const Bundle *b, const RecordGenomeNames *names, const char *prefix,
                        const char *origin, RecordGenomes *t, Status *st);
/* Genome i (0 <= i < t->n) into out (replaced; left empty on failure):
 * n_inputs / n_outputs are the counts of input+bias / output kinds, then
 * genome_validate. 0, ST_FORMAT or ST_NOMEM. */
int record_genome_get(const RecordGenomes *t, size_t i, Genome *out, Status *st);
/* Row of genome id `id`, or -1. */
long record_genomes_find(const RecordGenomes *t, int64_t id);

/* --genome best|ID, for every command that picks a genome of a
 * checkpoint: "best" gives *id = -1, a decimal id >= 0 gives it. 0, or
 * ST_USAGE with "--genome S: expected 'best' or a genome id (integer >=
 * 0)". */
int record_parse_which(const char *which, int64_t *id, Status *st);

/* ---- column tables ---------------------------------------------------- */

typedef enum RecordType { REC_I32, REC_U32, REC_I64, REC_F64 } RecordType;

#define REC_CKPT 1u     /* a dataset of the checkpoint (else: the wire only) */
#define REC_NONNEG 2u   /* on reading: finite and >= 0, else ST_FORMAT */
#define REC_CHAMPION 4u /* also a scalar (a row, for REC_STAGES) of /champion */
#define REC_BEHAVIOUR 16u /* [neat] selection = novelty's behaviour: a dataset of /population
                             in novelty runs only (not REC_CKPT, so other runs' files are as
                             they were) */
#define REC_STAGES 8u   /* a per-stage field: an array of RESULT_MAX_STAGES of the type; the
                           wire holds them all, a file a 2-D dataset of rows x the run's
                           stage count (n_stages of record_cols_put / _get) */

typedef struct RecordCol {
    const char *name; /* dataset name */
    RecordType type;  /* of the struct field; files hold int64 or float64 */
    size_t offset;    /* offsetof in the row struct */
    unsigned flags;   /* REC_* */
    const char *doc;
} RecordCol;

/* EvalResult's fields, in the order of /population's datasets and of the
 * wire image (common/wire.h). */
extern const RecordCol record_result_cols[];
extern const int record_result_n_cols;

/* One generation of the run's history (the best genome's numbers,
 * population means, the species count), /history's columns; the
 * per-stage ones (REC_STAGES) stage by stage. */
typedef struct RecordHistoryRow {
    int64_t generation, n_species;
    int64_t best_cells_larva, best_cells_adult, best_cells_added, best_cells_removed,
        best_cells_created;
    double best_fitness, mean_fitness, best_d1, best_d2, best_size_ratio;
    double mean_cells_added, mean_cells_removed, mean_size_ratio;
    /* the step guard ([run] step_guard): the champion re-scored at a quarter of the step, and
       each stage's relative change (d - d_quarter) / d_quarter; NaN when the guard is off */
    double champion_quarter_d1, champion_quarter_d2;
    double champion_step_error_d1, champion_step_error_d2;
    /* per stage: the best genome's distance, cells, cells added and removed during the stage's
       development; the population's means of those two; the step guard's distance and change */
    double best_stage_distance[RESULT_MAX_STAGES];
    int64_t best_stage_cells[RESULT_MAX_STAGES], best_stage_added[RESULT_MAX_STAGES],
        best_stage_removed[RESULT_MAX_STAGES];
    double mean_stage_added[RESULT_MAX_STAGES], mean_stage_removed[RESULT_MAX_STAGES];
    double champion_quarter_stage_distance[RESULT_MAX_STAGES];
    double champion_step_error_stage[RESULT_MAX_STAGES];
} RecordHistoryRow;

extern const RecordCol record_history_cols[];
extern const int record_history_n_cols;

/* Bytes a field of type t takes in a file's or the wire's image (8 or 4). */
size_t record_type_bytes(RecordType t);
/* Fields of col in a row: RESULT_MAX_STAGES for REC_STAGES, else 1. */
int record_col_count(const RecordCol *col);
/* Field k (0 <= k < record_col_count) of col in row as int64 / double
 * (ints widened). */
int64_t record_get_i64(const RecordCol *col, const void *row, int k);
double record_get_f64(const RecordCol *col, const void *row, int k);
/* Stores v into field k (narrowed to its type). */
void record_set_i64(const RecordCol *col, void *row, int k, int64_t v);
void record_set_f64(const RecordCol *col, void *row, int k, double v);

/* Appends one dataset per column of cols having every flag of `want`
 * (0: all), n rows of stride bytes from rows: int64 for integer fields,
 * float64 for doubles; a REC_STAGES column as n x n_stages (its first
 * n_stages fields, 1..RESULT_MAX_STAGES; ST_INVALID otherwise). */
int record_cols_put(Bundle *b, const RecordCol *cols, int n_cols, unsigned want, const void *rows,
                    size_t stride, size_t n, int n_stages, Status *st);
/* Reads those datasets back into n rows (each exactly n long, a
 * REC_STAGES one n x n_stages, of its type; REC_NONNEG columns checked;
 * the per-stage fields past n_stages set to 0). origin names the group in
 * messages ("FILE: dataset /population"). */
int record_cols_get(const Bundle *b, const RecordCol *cols, int n_cols, unsigned want, void *rows,
                    size_t stride, size_t n, int n_stages, const char *origin, Status *st);

#endif
