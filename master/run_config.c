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
};
#undef F
const int run_cfg_n_keys = (int)(sizeof run_cfg_keys / sizeof run_cfg_keys[0]);
