/* SPDX-License-Identifier: GPL-3.0-or-later */
/* neat_config.c - the [neat] table. Defaults are the paper's values where
 * it states them, else the authors' known MultiNEAT values
 * (the paper's reference for them), else MultiNEAT's example configuration; each doc says
 * which. configs/xor.ini holds NEAT 2002's XOR settings. */
#include <stddef.h>
#include <string.h>

#include "neat.h"

#define F(x) offsetof(NeatParams, x)
#define ACTS "sigmoid|signed_sigmoid|linear"
const CfgKey neat_cfg_keys[] = {
    {"population", CFG_INT, "genomes", "300", 2, 1e6, NULL, F(population), 0,
     "genomes per generation. paper: 300"},
    {"init_hidden", CFG_INT, "nodes", "6", 0, 1000, NULL, F(init_hidden), 0,
     "hidden nodes in the initial layer (inputs -> hidden -> outputs, fully connected; 0 = "
     "inputs -> outputs). paper: one hidden layer, size not stated; 6 = the GRN's input count"},
    {"init_weight", CFG_DOUBLE, "", "1.0", 0, 100, NULL, F(init_weight), 0,
     "initial weights uniform in [-w, w]. paper: random weights, range not stated; MultiNEAT "
     "randomises in [-1, 1]"},
    {"hidden_act", CFG_ENUM, "", "signed_sigmoid", 0, 0, ACTS, F(hidden_act), 0,
     "activation of hidden nodes. paper: sigmoidal only; MultiNEAT's signed sigmoid"},
    {"output_act", CFG_ENUM, "", "signed_sigmoid", 0, 0, ACTS, F(output_act), 0,
     "activation of output nodes. paper: sigmoidal only; MultiNEAT's signed sigmoid"},
    {"act_slope", CFG_DOUBLE, "", "1.0", 0.01, 100, NULL, F(act_slope), 0,
     "sigmoid slope s in 1/(1+exp(-s x)). paper: not stated; MultiNEAT default 1 (NEAT 2002: "
     "4.9)"},
    {"survival_rate", CFG_DOUBLE, "", "0.25", 0, 1, NULL, F(survival_rate), 0,
     "parents drawn from the top floor(rate n + 1) + 1 members of a species. paper: not "
     "stated; MultiNEAT default 0.25"},
    {"crossover_rate", CFG_DOUBLE, "", "0.75", 0, 1, NULL, F(crossover_rate), 0,
     "P(a child is made by crossover). paper: not stated; MultiNEAT default 0.75"},
    {"mutate_after_crossover", CFG_DOUBLE, "", "0.25", 0, 1, NULL, F(mutate_after_crossover), 0,
     "P(a crossover child is also mutated; children not made by crossover always are). paper: "
     "not stated; MultiNEAT OverallMutationRate 0.25"},
    {"interspecies_rate", CFG_DOUBLE, "", "0.0001", 0, 1, NULL, F(interspecies_rate), 0,
     "P(the second parent comes from another species). paper: not stated; MultiNEAT default "
     "0.0001"},
    {"multipoint_rate", CFG_DOUBLE, "", "0.75", 0, 1, NULL, F(multipoint_rate), 0,
     "P(multipoint crossover: each matching gene from a random parent; else weights "
     "averaged). paper: not stated; MultiNEAT default 0.75"},
    {"disabled_inherit", CFG_DOUBLE, "", "0.75", 0, 1, NULL, F(disabled_inherit), 0,
     "P(a matching gene disabled in either parent stays disabled). paper: not stated; NEAT "
     "2002: 0.75"},
    {"elite_min_size", CFG_INT, "genomes", "1", 1, 1e6, NULL, F(elite_min_size), 0,
     "a species' champion is copied unchanged when the species gets at least this many "
     "offspring. paper: not stated; MultiNEAT copies every champion (1); NEAT 2002's code: 6 "
     "(more than 5 expected offspring)"},
    {"clone_distance", CFG_DOUBLE, "", "1e-5", 0, 1e3, NULL, F(clone_distance), 0,
     "a child within this compatibility distance of a parent, or identical to a sibling, is "
     "mutated again (no exact clones). paper: not stated; MultiNEAT 1e-5"},
    {"mutation_scheme", CFG_ENUM, "", "roulette", 0, 0, "roulette|independent|neat2002",
     F(mutation_scheme), 0,
     "roulette: one mutation per mutated child, picked in proportion to the p_* values "
     "(MultiNEAT); independent: each p_* applied on its own, structure then weights; neat2002: "
     "add node, else add link, else remove link, else weights, each with its p_* (NEAT 2002's "
     "code: a structural mutation leaves the weights alone). paper: not stated; MultiNEAT"},
    {"p_mutate_weights", CFG_DOUBLE, "", "0.75", 0, 1, NULL, F(p_mutate_weights), 0,
     "weight mutation probability. paper: not stated; MultiNEAT default 0.75"},
    {"p_add_node", CFG_DOUBLE, "", "0.01", 0, 1, NULL, F(p_add_node), 0,
     "add-node (split a link) probability. paper: not stated; MultiNEAT default 0.01"},
    {"p_add_link", CFG_DOUBLE, "", "0.07", 0, 1, NULL, F(p_add_link), 0,
     "add-link probability (cycle-closing links rejected). paper: not stated; MultiNEAT "
     "default 0.07"},
    {"p_remove_link", CFG_DOUBLE, "", "0.01", 0, 1, NULL, F(p_remove_link), 0,
     "remove-link probability. paper: not stated; MultiNEAT default 0.01"},
    {"link_tries", CFG_INT, "", "128", 1, 1e6, NULL, F(link_tries), 0,
     "attempts to find a legal new link. paper: not stated; MultiNEAT default 128"},
    {"split_bias", CFG_BOOL, "", "false", 0, 1, NULL, F(split_bias), 0,
     "may add-node split a link from the bias. paper: not stated; MultiNEAT never does"},
    {"split_keeps_disabled", CFG_BOOL, "", "false", 0, 1, NULL, F(split_keeps_disabled), 0,
     "add-node keeps the split link disabled (NEAT 2002) instead of deleting it (MultiNEAT). "
     "paper: not stated; MultiNEAT"},
    {"split_old_first", CFG_BOOL, "", "false", 0, 1, NULL, F(split_old_first), 0,
     "add-node in a genome of under 15 genes splits the oldest enabled non-bias link, moving "
     "on to each later one with P 0.3 (and doing nothing past the last), as NEAT 2002's code "
     "does; false: a uniformly chosen link. paper: not stated; MultiNEAT uniform"},
    {"link_reenable", CFG_BOOL, "", "true", 0, 1, NULL, F(link_reenable), 0,
     "add-link that picks a disabled gene's ends re-enables it; false: it counts as existing "
     "and another pair is tried (NEAT 2002's code). paper: not stated; this engine's default"},
    {"weight_severe", CFG_DOUBLE, "", "0.25", 0, 1, NULL, F(weight_severe), 0,
     "P(a weight mutation replaces every weight). paper: not stated; MultiNEAT "
     "MutateWeightsSevereProb 0.25"},
    {"weight_rate", CFG_DOUBLE, "", "1.0", 0, 1, NULL, F(weight_rate), 0,
     "per-gene P(changed) in a non-severe weight mutation. paper: not stated; MultiNEAT "
     "WeightMutationRate 1.0"},
    {"weight_replace_rate", CFG_DOUBLE, "", "0", 0, 1, NULL, F(weight_replace_rate), 0,
     "per changed gene, P(replaced rather than perturbed). paper: not stated; MultiNEAT 0 "
     "(NEAT 2002: 0.1)"},
    {"weight_perturb_power", CFG_DOUBLE, "", "1.0", 0, 100, NULL, F(weight_perturb_power), 0,
     "perturbation on [-power, power] (weight_dist; triangular: power (u1 - u2), u uniform on "
     "[0,1)). paper: not stated; MultiNEAT 1.0 (NEAT 2002's code: 2.5, uniform)"},
    {"weight_replace_power", CFG_DOUBLE, "", "1.0", 0, 100, NULL, F(weight_replace_power), 0,
     "replacement (and new-link) weight on [-power, power] (weight_dist). paper: not stated; "
     "MultiNEAT 1.0"},
    {"weight_dist", CFG_ENUM, "", "triangular", 0, 0, "triangular|uniform", F(weight_dist), 0,
     "distribution of perturbations, replacements and new-link weights: triangular power (u1 - "
     "u2) (MultiNEAT) or uniform power (2 u - 1) (NEAT 2002: uniformly perturbed). paper: not "
     "stated; MultiNEAT"},
    {"new_link_power", CFG_DOUBLE, "", "-1", -1, 100, NULL, F(new_link_power), 0,
     "power of a new link's random weight; < 0: weight_replace_power (MultiNEAT). paper: not "
     "stated; MultiNEAT (NEAT 2002's code: 1.0)"},
    {"max_weight", CFG_DOUBLE, "", "8", 0.001, 1e6, NULL, F(max_weight), 0,
     "weights clamped to [-max, max]. paper: not stated; MultiNEAT 8"},
    {"innovations_forever", CFG_BOOL, "", "true", 0, 1, NULL, F(innovations_forever), 0,
     "keep innovation records for the whole run (the same structural mutation gets the same "
     "number in any generation), or clear them every generation (NEAT 2002: only within a "
     "generation). paper: authors' MultiNEAT InnovationsForever on"},
    {"c_excess", CFG_DOUBLE, "", "1.0", 0, 1e6, NULL, F(c_excess), 0,
     "compatibility coefficient of excess genes. paper: not stated; authors' MultiNEAT 1.0"},
    {"c_disjoint", CFG_DOUBLE, "", "1.0", 0, 1e6, NULL, F(c_disjoint), 0,
     "compatibility coefficient of disjoint genes. paper: not stated; authors' MultiNEAT 1.0"},
    {"c_weight", CFG_DOUBLE, "", "1.5", 0, 1e6, NULL, F(c_weight), 0,
     "compatibility coefficient of the mean |weight difference| of matching genes. paper: not "
     "stated; authors' MultiNEAT 1.5"},
    {"compat_norm", CFG_ENUM, "", "none", 0, 0, "none|larger|neat2002", F(compat_norm), 0,
     "divide excess and disjoint by N: none (N = 1, MultiNEAT), larger (N = genes of the "
     "larger genome), neat2002 (larger, but 1 below 20 genes). paper: not stated; MultiNEAT"},
    {"compat_threshold", CFG_DOUBLE, "", "5.0", 0, 1e6, NULL, F(compat_threshold), 0,
     "initial compatibility threshold. paper: not stated; authors' MultiNEAT 5.0"},
    {"dynamic_compat", CFG_BOOL, "", "true", 0, 1, NULL, F(dynamic_compat), 0,
     "adjust the threshold to keep min_species..max_species. paper: not stated; authors' "
     "MultiNEAT on"},
    {"compat_min", CFG_DOUBLE, "", "0.2", 0, 1e6, NULL, F(compat_min), 0,
     "threshold floor. paper: not stated; MultiNEAT 0.2"},
    {"compat_change", CFG_DOUBLE, "", "0.2", 0, 1e6, NULL, F(compat_change), 0,
     "threshold step. paper: not stated; MultiNEAT 0.2"},
    {"species_parent_first", CFG_BOOL, "", "true", 0, 1, NULL, F(species_parent_first), 0,
     "a child joins its first parent's species when within the threshold of its "
     "representative, else the first compatible species; false: always the first compatible "
     "species in creation order (NEAT 2002's code). paper: not stated; this engine's default"},
    {"compat_retries", CFG_INT, "", "10", 0, 1000, NULL, F(compat_retries), 0,
     "re-speciations per generation while the species count is out of bounds (threshold "
     "search: doubling steps, then bisection). paper: not stated; MultiNEAT steps once per "
     "generation (0); 10 keeps the count within bounds every generation"},
    {"min_species", CFG_INT, "species", "5", 1, 1e6, NULL, F(min_species), 0,
     "fewest species wanted. paper: not stated; authors' MultiNEAT 5"},
    {"max_species", CFG_INT, "species", "30", 1, 1e6, NULL, F(max_species), 0,
     "most species wanted. paper: not stated; authors' MultiNEAT 30"},
    {"young_age", CFG_INT, "generations", "5", 0, 1e6, NULL, F(young_age), 0,
     "species younger than this get young_boost. paper: not stated; authors' MultiNEAT 5"},
    {"young_boost", CFG_DOUBLE, "", "1.1", 0, 1e6, NULL, F(young_boost), 0,
     "fitness multiplier of young species. paper: not stated; authors' MultiNEAT 1.1"},
    {"old_age", CFG_INT, "generations", "30", 0, 1e7, NULL, F(old_age), 0,
     "species older than this get old_penalty. paper: not stated; authors' MultiNEAT 30"},
    {"old_penalty", CFG_DOUBLE, "", "1.0", 0, 1e6, NULL, F(old_penalty), 0,
     "fitness multiplier of old species. paper: not stated; authors' MultiNEAT 1.0 (no effect)"},
    {"dropoff_age", CFG_INT, "generations", "50", 0, 1e7, NULL, F(dropoff_age), 0,
     "a species without improvement for more than this many generations gets no offspring, "
     "except the best species (0: never). paper: not stated; authors' MultiNEAT "
     "SpeciesDropoffAge 50"},
    {"stagnation_delta", CFG_DOUBLE, "", "0", 0, 1e12, NULL, F(stagnation_delta), 0,
     "a species' best fitness must rise by more than this to count as improvement. paper: not "
     "stated; authors' MultiNEAT 0"},
    {"kill_worst_every", CFG_INT, "generations", "15", 0, 1e7, NULL, F(kill_worst_every), 0,
     "every N generations the species with the lowest best fitness (not young, not the best) "
     "is removed (0: never). paper: not stated; authors' MultiNEAT KillWorstSpeciesEach 15"},
    {"selection", CFG_ENUM, "", "fitness", 0, 0, "fitness|nsga2|novelty", F(selection),
     CFG_IDENTITY_UNLESS_DEFAULT,
     "what reproduction reads as a genome's fitness: fitness (the evaluation's, the paper's "
     "sqrt(dL dA)); nsga2 (Deb et al. 2002: Pareto front, then crowding, over the stage "
     "distances, as a rank score in (0, 1]; /history/pareto holds the front); novelty (Lehman & "
     "Stanley 2011: the sparseness of each stage's final centre-of-mass displacement (dx, dy) "
     "against the generation and an archive, /novelty). Not fitness: species stagnation "
     "(dropoff_age) is not applied. paper: fitness (sqrt(dL dA)); it expected a multi-objective "
     "algorithm to do better and names novelty search as future work"},
    {"novelty_k", CFG_INT, "genomes", "15", 1, 1e6, NULL, F(novelty_k), CFG_IDENTITY_UNLESS_DEFAULT,
     "selection = novelty: a behaviour's novelty is its mean distance to this many nearest "
     "neighbours among the generation and the archive. paper: not stated; Lehman & Stanley "
     "2011: 15"},
    {"novelty_threshold", CFG_DOUBLE, "L", "1.0", 1e-9, 1e9, NULL, F(novelty_threshold),
     CFG_IDENTITY_UNLESS_DEFAULT,
     "selection = novelty: initial archive threshold rho_min (a behaviour more novel than it "
     "joins the archive; behaviours are the centre-of-mass displacements dx, dy of each stage). "
     "paper: not stated; 1 L = one cell diameter, adjusted by novelty_stall and novelty_add_max"},
    {"novelty_stall", CFG_INT, "generations", "8", 0, 1e7, NULL, F(novelty_stall),
     CFG_IDENTITY_UNLESS_DEFAULT,
     "selection = novelty: after this many generations in a row without an addition rho_min is "
     "lowered 5 % (0: never). paper: not stated; Lehman & Stanley 2011 lowered it after 2,500 "
     "evaluations without one (8 generations of 300)"},
    {"novelty_add_max", CFG_INT, "genomes", "4", 0, 1e6, NULL, F(novelty_add_max),
     CFG_IDENTITY_UNLESS_DEFAULT,
     "selection = novelty: more additions than this in one generation raise rho_min 20 %. "
     "paper: not stated; Lehman & Stanley 2011: more than 4"},
};
#undef F
#undef ACTS
const int neat_cfg_n_keys = (int)(sizeof neat_cfg_keys / sizeof neat_cfg_keys[0]);

int neat_params_default(NeatParams *p, Status *st)
{
    memset(p, 0, sizeof *p);
    CfgSection sec = {"neat", neat_cfg_keys, neat_cfg_n_keys, p};
    CfgSet set = {&sec, 1, NULL};
    int rc = cfg_set_defaults(&set, st);
    cfg_set_release(&set);
    return rc;
}
