/* SPDX-License-Identifier: GPL-3.0-or-later */
/* schema.h - every name a checkpoint file holds, in one place (docs/evolve.md
 * shows the layout): the root attributes, the groups, the genome
 * tables' datasets and the NEAT state's. The per-genome result columns of
 * /population and the per-generation columns of /history are tables
 * (common/record.h: RecordCol, the way CfgKey drives the config), their
 * names given there once.
 *
 * tools/mm_schema.py mirrors these names for figures.py; the test
 * test_record_python_mirror_agrees (tests/test_record.c) fails when the
 * two disagree and writes the file the header implies.
 *
 * A name here is part of the file format: changing one changes
 * CKPT_FORMAT_VERSION (common/ckpt.h) too. */
#ifndef MM_SCHEMA_H
#define MM_SCHEMA_H

/* ---- root attributes (CkptMeta) ---------------------------------------- */
#define SCHEMA_ATTR_FORMAT "format"
#define SCHEMA_ATTR_FORMAT_VERSION "format_version"
#define SCHEMA_ATTR_CONFIG_HASH "config_hash"
#define SCHEMA_ATTR_CONFIG_TEXT "config_text"
#define SCHEMA_ATTR_CONFIG_RESOLVED "config_resolved"
#define SCHEMA_ATTR_GIT_REV "git_rev"
#define SCHEMA_ATTR_GENERATION "generation"
#define SCHEMA_ATTR_SCENARIO "scenario"
#define SCHEMA_ATTR_STAGES "stages" /* the life cycle, "water:600, land:600" */

/* ---- groups ------------------------------------------------------------ */
#define SCHEMA_GROUP_NEAT "neat"             /* the NEAT state (below) */
#define SCHEMA_GROUP_POPULATION "population" /* genome tables + result columns + species */
#define SCHEMA_GROUP_CHAMPION "champion"     /* the best-ever genome + its scores */
#define SCHEMA_GROUP_HISTORY "history"       /* one row per generation + its champions */
/* Prefix of the generation champions' genome tables inside /history, and
 * the group path they make. */
#define SCHEMA_HISTORY_CHAMPION_PREFIX "champion/"
#define SCHEMA_GROUP_HISTORY_CHAMPION "history/champion"
/* [neat] selection = nsga2: the run's Pareto front inside /history (its
 * genome tables under the prefix, beside them the generation each was
 * evaluated in and its objectives). */
#define SCHEMA_HISTORY_PARETO_PREFIX "pareto/"
#define SCHEMA_GROUP_HISTORY_PARETO "history/pareto"
#define SCHEMA_PARETO_GENERATION "pareto/generation"
#define SCHEMA_PARETO_STAGE_DISTANCE "pareto/stage_distance" /* genomes x stages */

/* [neat] selection = novelty: the archive (master/neat/neat_select.h),
 * its behaviours (archived x 2 stages: dx, dy of stage 1, dx, dy of stage
 * 2, ...), who showed each and when, and the dynamic threshold; beside
 * the result columns of /population, stage_dx and stage_dy. */
#define SCHEMA_GROUP_NOVELTY "novelty"
#define SCHEMA_NOVELTY_BEHAVIOUR "behaviour"
#define SCHEMA_NOVELTY_GENOME_ID "genome_id"
#define SCHEMA_NOVELTY_GENERATION "generation"
#define SCHEMA_NOVELTY_THRESHOLD "threshold"
#define SCHEMA_NOVELTY_STALL "stall"

/* ---- genome tables in /population, /champion, /history/champion -------- */
/* n genomes: node_offset and conn_offset (n + 1 each), genome_id (n), the
 * node columns (sum of node counts), the connection columns (sum of
 * connection counts); record.h's RecordGenomeNames orders them. */
#define SCHEMA_GT_GENOME_ID "genome_id"
#define SCHEMA_GT_NODE_OFFSET "node_offset"
#define SCHEMA_GT_CONN_OFFSET "conn_offset"
#define SCHEMA_GT_NODE_ID "node_id"
#define SCHEMA_GT_NODE_KIND "node_kind"
#define SCHEMA_GT_NODE_ACT "node_act"
#define SCHEMA_GT_CONN_INNOV "conn_innov"
#define SCHEMA_GT_CONN_IN "conn_in"
#define SCHEMA_GT_CONN_OUT "conn_out"
#define SCHEMA_GT_CONN_WEIGHT "conn_weight"
#define SCHEMA_GT_CONN_ENABLED "conn_enabled"

/* The result columns (record_result_cols) and history columns
 * (record_history_cols) have their names in their tables; these two are
 * also looked up on their own (inspect, the benchmarks). */
#define SCHEMA_RES_FITNESS "fitness"
#define SCHEMA_HIST_GENERATION "generation"

/* /population beside the result columns: each genome's species id. */
#define SCHEMA_POP_SPECIES "species"
/* /champion beside its genome tables: the generation it was found in. */
#define SCHEMA_CHAMP_GENERATION "generation"

/* ---- /neat: the NEAT state (master/neat/neat_io.c) --------------------- */
#define SCHEMA_NEAT_META "meta"
#define SCHEMA_NEAT_RUN_SEED "run_seed"
#define SCHEMA_NEAT_THRESHOLD "threshold"
#define SCHEMA_NEAT_BEST_FITNESS "best_fitness"
/* its genome tables: the population, one representative per species, the
 * best-ever genome */
#define SCHEMA_NEAT_GENOME_ID "genome/id"
#define SCHEMA_NEAT_NODE_OFFSET "genome/node_offset"
#define SCHEMA_NEAT_CONN_OFFSET "genome/conn_offset"
#define SCHEMA_NEAT_NODE_ID "node/id"
#define SCHEMA_NEAT_NODE_KIND "node/kind"
#define SCHEMA_NEAT_NODE_ACT "node/act"
#define SCHEMA_NEAT_CONN_INNOV "conn/innov"
#define SCHEMA_NEAT_CONN_IN "conn/in"
#define SCHEMA_NEAT_CONN_OUT "conn/out"
#define SCHEMA_NEAT_CONN_WEIGHT "conn/weight"
#define SCHEMA_NEAT_CONN_ENABLED "conn/enabled"
#define SCHEMA_NEAT_POP_SPECIES "population/species"
#define SCHEMA_NEAT_SPECIES_ID "species/id"
#define SCHEMA_NEAT_SPECIES_AGE "species/age"
#define SCHEMA_NEAT_SPECIES_STAGNATION "species/stagnation"
#define SCHEMA_NEAT_SPECIES_BEST_FITNESS "species/best_fitness"
#define SCHEMA_NEAT_INNOV_KIND "innov/kind"
#define SCHEMA_NEAT_INNOV_A "innov/a"
#define SCHEMA_NEAT_INNOV_B "innov/b"
#define SCHEMA_NEAT_INNOV_VALUE "innov/value"

#endif
