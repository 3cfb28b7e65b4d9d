/* SPDX-License-Identifier: GPL-3.0-or-later */
/* run_config.h - the [run] section: what a run is (seed, length) and how
 * it is kept (checkpoint interval, verbosity). */
#ifndef MM_RUN_CONFIG_H
#define MM_RUN_CONFIG_H

#include <stdint.h>

#include "common/config.h"

typedef struct RunParams {
    uint64_t seed;        /* run seed: every random stream derives from it */
    int generations;      /* stop after this many generations */
    int checkpoint_every; /* write DIR/checkpoint.h5 every K generations */
    int quiet;            /* no progress line per generation */
    int step_guard;       /* re-score each generation's champion at a quarter of the step */
    double step_guard_warn; /* one warning line when a stage's relative change exceeds this */
} RunParams;

extern const CfgKey run_cfg_keys[];
extern const int run_cfg_n_keys;

#endif
