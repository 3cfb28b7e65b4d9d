/* SPDX-License-Identifier: GPL-3.0-or-later */
/* args.h - the one command-line parser of every subcommand and benchmark:
 * a table of flags (ArgOpt, as CfgKey drives the config) and the
 * positional arguments, parsed in one pass.
 *
 * Every refusal is one line in st (ST_USAGE) that names the command and
 * the flag and says what was expected:
 *   "bench convergence: --top 0: expected an integer in 1..300"
 *   "bench convergence: --top needs a value (an integer in 1..300)"
 *   "bench scaling: unknown argument '--sizes' (usage: metamorph bench scaling ...)"
 *   "eval: unexpected argument extra (usage: metamorph eval ...)"
 * Numbers are read whole (strtol / strtoull / strtod with the end
 * checked): "12x", "", "1e999" and out-of-range values are refused, never
 * truncated as atoi would. Not collective; no allocation. */
#ifndef MM_ARGS_H
#define MM_ARGS_H

#include <stdint.h>

#include "common/status.h"

typedef enum ArgKind {
    ARG_FLAG,   /* no value: *(int *)out = 1 */
    ARG_INT,    /* int in [lo, hi] */
    ARG_U64,    /* uint64_t in [lo, hi] (decimal, no sign) */
    ARG_DOUBLE, /* finite double in [lo, hi] ((lo, hi] with ARG_LO_OPEN) */
    ARG_STR,    /* the next argument as it is: *(const char **)out */
    ARG_CHOICE  /* one of the names in `expected` ("water|land"): *(const char **)out */
} ArgKind;

#define ARG_LO_OPEN 1u

typedef struct ArgOpt {
    const char *flag; /* "--top"; aliases are separate rows */
    ArgKind kind;
    void *out;
    double lo, hi;         /* numbers only */
    unsigned flags;        /* ARG_LO_OPEN */
    const char *expected;  /* what "expected ..." says; NULL: from the kind and range */
    int *given;            /* when not NULL: set to 1 when the flag appears */
} ArgOpt;

typedef struct ArgSpec {
    const char *cmd;   /* "bench convergence", the messages' first word(s) */
    const char *usage; /* the whole usage after "metamorph " */
    const ArgOpt *opts;
    int n_opts;
    const char **pos; /* room for max_pos positional arguments (NULL: none allowed) */
    int max_pos;
    int *n_pos; /* how many came (may be NULL) */
} ArgSpec;

/* A comma-separated list of integers in [lo, hi] ("4,16,32"), at most
 * max of them, into out[0..*n). 0, or ST_USAGE "CMD: FLAG V: expected
 * comma-separated integers in LO..HI (at most MAX)". */
int args_int_list(const char *cmd, const char *flag, const char *v, int lo, int hi, int *out,
                  int max, int *n, Status *st);

/* Parses argv[1..argc) (argv[0] is the command's name). Values already
 * in the out pointers are the defaults. 0, or ST_USAGE with one line. */
int args_parse(const ArgSpec *spec, int argc, char **argv, Status *st);

#endif
