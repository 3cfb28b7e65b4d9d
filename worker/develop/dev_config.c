/* SPDX-License-Identifier: GPL-3.0-or-later */
/* dev_config.c - the [dev] section: the paper's developmental constants
 * and the few rules it leaves open. */
#include <stddef.h>

#include "dev.h"

#define F(x) offsetof(DevParams, x)
const CfgKey dev_cfg_keys[] = {
    {"max_cells", CFG_INT, "cells", "256", 1, DEV_MAX_CELLS_HARD, NULL, F(max_cells), 0,
     "hard limit of live cells; divisions beyond it do not happen. paper: 256"},
    {"max_cells_created", CFG_INT, "cells", "1024", 1, 1e9, NULL, F(max_cells_created), 0,
     "a genome that created more cells than this over its development (the first included) has "
     "its fitness multiplied by cell_limit_penalty. paper: 1024"},
    {"cell_limit_penalty", CFG_DOUBLE, "", "0.1", 0, 1, NULL, F(cell_limit_penalty), 0,
     "fitness factor above max_cells_created. paper: 0.1 (\"reducing their fitness value by "
     "90%\")"},
    {"update_every", CFG_INT, "steps", "30", 1, 1e6, NULL, F(update_every), 0,
     "development steps between synchronous GRN updates (the first at step 0). paper: 30"},
    {"larva_steps", CFG_INT, "steps", "600", 0, 1e7, NULL, F(larva_steps), 0,
     "development steps before the first (larval) evaluation. paper: 600"},
    {"adult_steps", CFG_INT, "steps", "600", 0, 1e7, NULL, F(adult_steps), 0,
     "further development steps, resumed from the saved larval state, before the second "
     "evaluation; the GRN time input runs 0 -> 1 over larva_steps + adult_steps. paper: 600"},
    {"radius", CFG_DOUBLE, "L", "0.5", 0.05, 10, NULL, F(radius), 0,
     "cell radius: daughters are placed one diameter from the mother and neighbour springs rest "
     "at one diameter (the sum of radii). paper: not stated (\"uniform size\"); 0.5 makes a "
     "diameter sim's length unit L"},
    {"link_factor", CFG_DOUBLE, "diameters", "1.5", 0.5, 10, NULL, F(link_factor), 0,
     "Delaunay links longer than this many cell diameters are dropped. paper: 1.5 (\"150% of "
     "cell's diameter\")"},
    {"free_factor", CFG_DOUBLE, "diameters", "0.5", 0.05, 0.95, NULL, F(free_factor), 0,
     "a division spot (one diameter from the mother) is occupied when a cell centre lies within "
     "this many diameters of it. paper: \"allowed to occur if and only if the space in the "
     "direction of division is not occupied already by another cell\"; 0.5 (one radius) reads it "
     "literally: the spot is occupied when it lies inside another cell's disc, so a cell may "
     "divide into the gap between two touching neighbours (the discs then push apart, the "
     "paper's elastic collisions) and bodies grow inside, not only at the rim. 0.75 (before) "
     "refused a direction within 45 degrees of any touching neighbour: interior cells never "
     "divided, 93.6 % of 251k wanted divisions of 2000 random genomes were refused, and no adult "
     "reached 256 cells; at 0.5, 92.4 % of 492k, 0.1 % reach 256 and created cells go up to 469 "
     "(bench growth)"},
    {"coord_scale", CFG_DOUBLE, "L", "8", 1e-3, 1e6, NULL, F(coord_scale), 0,
     "GRN x, y inputs = (position - first cell's position) / coord_scale. paper: not stated "
     "(\"scaled\"); 8 L is about the radius of a round 256-cell embryo, so inputs stay near "
     "[-1, 1]"},
    {"sigmoid_slope", CFG_DOUBLE, "", "1", 0.01, 100, NULL, F(sigmoid_slope), 0,
     "slope a of the GRN's signed sigmoid 2/(1+exp(-a x))-1. paper: sigmoidal, slope not stated; "
     "MultiNEAT's example configuration uses 1"},
    {"lazy_triangulation", CFG_BOOL, "", "true", 0, 1, NULL, F(lazy_triangulation),
     CFG_NOT_IDENTITY,
     "re-triangulate only after births/deaths or when the last triangulation stops being "
     "Delaunay (checked every step with guarded in-circle tests); false re-triangulates every "
     "step. Bit-identical results either way (test_develop), so not part of the run identity"},
};
#undef F
const int dev_cfg_n_keys = (int)(sizeof dev_cfg_keys / sizeof dev_cfg_keys[0]);

void dev_params_default(DevParams *p)
{
    CfgSection sec = {"dev", dev_cfg_keys, dev_cfg_n_keys, p};
    CfgSet set = {&sec, 1, NULL};
    cfg_set_defaults(&set, NULL);
    cfg_set_release(&set);
}
