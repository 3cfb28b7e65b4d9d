/* SPDX-License-Identifier: GPL-3.0-or-later */
#include "run_config.h"

#include <stddef.h>

#define F(x) offsetof(RunParams, x)
const CfgKey run_cfg_keys[] = {
    {"seed", CFG_U64, "", "1", 0, 1.8446744073709552e19, NULL, F(seed), 0,
     "run seed; every random stream derives from (seed, generation, genome id, purpose). "
     "paper: 20 seeds per scenario, values not stated"},
    {"generations", CFG_INT, "generations", "2000", 1, 1e7, NULL, F(generations), CFG_NOT_IDENTITY,
     "generations to run (evolve --generations overrides). paper: 2000"},
    {"checkpoint_every", CFG_INT, "generations", "10", 1, 1e7, NULL, F(checkpoint_every),
     CFG_NOT_IDENTITY,
     "checkpoint interval, and at the end and on a signal. paper: not stated; 10 bounds the "
     "work lost to a kill to about 10 generations"},
    {"quiet", CFG_BOOL, "", "false", 0, 1, NULL, F(quiet), CFG_NOT_IDENTITY,
     "no progress line per generation (evolve --quiet sets it)"},
    {"step_guard", CFG_BOOL, "", "true", 0, 1, NULL, F(step_guard), 0,
     "re-score every generation's champion at a quarter of its step and write the relative "
     "change of each stage's distance to /history (champion_step_error_d1, _d2; per stage "
     "champion_step_error_stage): shows when a "
     "run's scores are numerical artefacts that selection exploits. Costs one evaluation at 4x "
     "per generation, run after the generation's evaluations. paper: not stated"},
    {"step_guard_warn", CFG_DOUBLE, "", "0.3", 0, 1e9, NULL, F(step_guard_warn), CFG_NOT_IDENTITY,
     "one warning line when a stage of the champion (any stage of a longer life) changes by more "
     "than this (relative) at a "
     "quarter of the step. paper: not stated; 0.3, the worst change the land convergence test "
     "allows"},
};
#undef F
const int run_cfg_n_keys = (int)(sizeof run_cfg_keys / sizeof run_cfg_keys[0]);
