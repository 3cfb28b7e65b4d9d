/* SPDX-License-Identifier: GPL-3.0-or-later */
/* params.c - the [sim] config table: every physical constant of the
 * locomotion and development physics, with unit, default and reason.
 *
 * Unit system: length L = one cell diameter, mass M = one cell, time s.
 * Each constant the paper leaves open is chosen on a physical benchmark
 * against the mechanism the paper states (its doc string says which); the
 * step follows from them: w_max ~ 3.5 sqrt(k/m) ~ 220 rad/s for a 256-mass
 * body at k = 4000, h_crit ~ 9 ms for semi-implicit Euler, times
 * dt_safety (0.5 in water, 0.25 on land). */
#include "sim_internal.h"

#include <stddef.h>

#define F(x) offsetof(SimParams, x)
const CfgKey sim_cfg_keys[] = {
    {"node_mass", CFG_DOUBLE, "M", "1", 1e-6, 1e6, NULL, F(node_mass), 0,
     "mass of every point mass. paper: uniform, value not stated; 1 defines the mass unit"},
    {"k_spring", CFG_DOUBLE, "M/s^2", "4000", 1e-3, 1e9, NULL, F(k_spring), 0,
     "Hooke constant shared by all springs. paper: one shared k, value not stated; chosen on "
     "the ring-down benchmark (bench calibrate: 2:1 ellipse bodies, actuation off, bent and "
     "released): the lowest bending period of the 256-cell body is 0.87 s at 4000 (1.7 s at "
     "1000), below period_min, so every body up to the 256-cell limit is driven below its "
     "resonance and its actuators' work grows with its cell count, the mechanism the paper "
     "states (\"the available power of actuators will be proportional to the number of cells\"); "
     "at 1000 with periods from 0.25 s large bodies were driven above resonance and went "
     "slower the bigger they were (bench scaling)"},
    {"c_spring", CFG_DOUBLE, "M/s", "5", 0, 1e9, NULL, F(c_spring), 0,
     "damping along each spring. paper: Hooke's law with damping, value not stated; 5 keeps "
     "random bodies driven near resonance below strain 1 (at 2, 2 of 16 random 6x6 walkers "
     "tore); it lowers the step limit ~10 % (c_eff = (c/k) lambda_max)"},
    {"c_body", CFG_DOUBLE, "1/s", "1.3", 0, 1e6, NULL, F(c_body), 0,
     "damping of every node's velocity relative to the body's rigid motion (translation and "
     "rotation), applied implicitly after the kick: v <- v_r + (v - v_r) / (1 + h c_body). It "
     "damps the deformation modes, a mode of frequency w by the ratio c_body / (2 w) (the slow "
     "modes most, where spring damping, c w / (2 k), hardly acts), and never the body's motion "
     "as a whole (momentum and angular momentum are kept). paper: not stated (\"Hooke's law "
     "with damping\"); 1.3 gives the lowest bending mode a damping ratio of 0.07 / 0.10 / 0.12 "
     "at 16 / 64 / 256 cells (ring-down, bench calibrate), so a tapped body rings a few "
     "cycles, as soft tissue does, instead of tens"},
    {"k_area", CFG_DOUBLE, "M/(L^2 s^2)", "6000", 0, 1e9, NULL, F(k_area), 0,
     "triangle pressure: f = -k_area (S - S0) dS/dx. paper: equilibrium area S0 per triangle, "
     "stiffness not stated; chosen on the fold benchmark (a triangle turned inside out, its "
     "springs at rest length, must unfold, as test_sim_inverted_triangle_recovers checks): "
     "at k_spring 4000 it stays inside out for k_area 2000-5000 (the springs' barrier through "
     "the flat shape holds it) and unfolds at 6000 and 8000; 6000 = 1.5 k_spring costs 12 % "
     "more steps than 2000 (bench physics)"},
    {"amplitude", CFG_DOUBLE, "", "0.2", 0, 0.45, NULL, F(amplitude), 0,
     "actuation amplitude A of equation (1). paper: 0.2"},
    {"period_min", CFG_DOUBLE, "s", "2", 1e-4, 1e4, NULL, F(period_min), 0,
     "shortest oscillation period (GRN output 0). paper: periods 'scaled to span desired "
     "range', range not stated; 2 s is 2.3 x the lowest bending period of the largest body "
     "(0.87 s, bench calibrate), so no body is driven through its resonance and bigger bodies "
     "are not penalised by it; at dt_max (10 ms) a period of 2 s has >= 200 steps"},
    {"period_max", CFG_DOUBLE, "s", "8", 1e-4, 1e4, NULL, F(period_max), 0,
     "longest oscillation period (GRN output 1). paper: not stated; 8 s spans two octaves "
     "above period_min, the range over which large bodies' quasi-static gaits and small "
     "bodies' fast ones both exist (1.25 cycles in the 10 s evaluation at the slowest)"},
    {"strain_max", CFG_DOUBLE, "", "10", 0.05, 100, NULL, F(strain_max), 0,
     "a spring with |len/L0 - 1| above this ends the run as diverged (flag STRAIN, fitness 0). "
     "paper: not stated (no such rule); 10 (eleven times the rest length) is reached only by a "
     "simulation that is blowing up, never by a body however it moves (actuation asks for at most "
     "0.4), so it guards against divergence without selecting against bodies that move hard "
     "(at 1 it zeroed up to 64 of 80 gaits of a 256-cell body)"},
    {"gravity", CFG_DOUBLE, "L/s^2", "30", 0, 1e4, NULL, F(gravity), 0,
     "land gravity. paper: gravity on land, value not stated; at 30 a flat body lying on the "
     "ground sags 0.7 / 2.3 / 5.2 % at 16 / 64 / 256 cells (sag benchmark, bench calibrate), "
     "so bodies keep their shape, and a gait cannot throw the body clear of the ground: at 5, "
     "evolved land gaits hopped and were airborne for whole cycles, the regime in which bench "
     "convergence found their distances chaotic"},
    {"friction", CFG_DOUBLE, "", "0.8", 0, 100, NULL, F(friction), 0,
     "Coulomb friction coefficient node-ground, bounded by the ground's normal impulse of the "
     "same step (rigid inelastic ground: no penetration, no bounce; sticks exactly). paper: "
     "friction on land, value not stated; 0.8 (rubber-like) gives walkers grip"},
    {"drag_normal", CFG_DOUBLE, "M/L^2", "1.15", 0, 1e9, NULL, F(drag_normal), 0,
     "normal drag per outline edge, f = -C_n len |v_n| v_n. paper: Sfakiotakis & Tsakiris 2006 "
     "resistive model, value not stated; C_n = rho C_d / 2 with the fluid as dense as the body "
     "(rho = 1.155 M/L^2, the cells' packing density, a neutrally buoyant swimmer) and C_d = 2 "
     "(a flat plate broadside): so the force on a body moving as a whole grows with its "
     "cross-section, the mechanism the paper states"},
    {"drag_tangential", CFG_DOUBLE, "M/L^2", "0.02", 0, 1e9, NULL, F(drag_tangential), 0,
     "tangential drag per outline edge. paper: not stated (normal >> tangential); 0.02 is skin "
     "friction of a body a few cells long at the speeds it swims (C_f ~ 0.03 at Re ~ 100-1000, "
     "times rho / 2), C_n / 57; the anisotropy is what makes undulation swim"},
    {"slope", CFG_DOUBLE, "deg", "10", -60, 60, NULL, F(slope), 0,
     "the uphill scene's ground rises by this angle towards +x; the scene is land in the slope's "
     "frame (gravity g sin(slope) down it, g cos(slope) into it) and its distance the centre of "
     "mass's displacement up the slope (0 for a body that slides or walks down). paper: 'running "
     "on a horizontal surface and uphill', angle not stated; 10 pulls a body down the slope with "
     "17 % of its weight, far below what friction holds (tan(slope) < friction: a resting body "
     "stays), so climbing is work, not luck"},
    {"shore_gravity", CFG_DOUBLE, "L/s^2", "6", 0, 1e4, NULL, F(shore_gravity), 0,
     "gravity in the shore scene (shallow water over ground: land's ground and friction, water's "
     "drag): the weight less the water's lift. paper: not stated (the shore a rescue robot "
     "crosses); 6 = land's 30 for a body 1.25 times as dense as the water, so feet still grip "
     "(friction is bounded by the lightened weight) while the water drags"},
    {"k_collide", CFG_DOUBLE, "M/s^2", "32000", 0, 1e9, NULL, F(k_collide), 0,
     "penalty stiffness node against outline edge (elastic collision, undamped). paper: masses "
     "'undergo elastic collisions with springs' 'to avoid self penetration', value not stated; "
     "chosen on that mechanism with the impact benchmark (bench calibrate: a node thrown head-on "
     "at an edge stops short of it below r sqrt(k_collide / mu), mu = 2/3 of a node's mass: 13.7 "
     "L/s at 2000, 27.4 at 8000, 54.8 at 32000) and eval's stageK_contact_gap on evolved bodies: "
     "of the top 20 champions of 8 populations of 300 at generation 100 (evolved at 2000), 140 of "
     "160 had a node reach an edge of their own body (gap < 0.01) at 2000, 48 at 8000, 6 at "
     "16000, 1 at 32000; their fastest contacts close at a median 21-26 L/s, 95th percentile "
     "46-54. It adds k_collide/m to the step's w^2: the 256-mass body's land step 3.37 -> 2.56 "
     "ms, water 4.82 -> 3.65 ms. At 2000 self-penetration made land distances step-dependent "
     "and chaotic (docs/physics.md, Self-collisions)"},
    {"collide_radius", CFG_DOUBLE, "L", "0.25", 0, 10, NULL, F(collide_radius), 0,
     "contact distance node-edge. paper: not stated; 0.25 L is below the 0.6 L a node's "
     "neighbours come at full contraction, so rest contacts never fire"},
    {"collide_skin", CFG_DOUBLE, "L", "0.25", 0.01, 10, NULL, F(collide_skin), 0,
     "candidate list margin; the list is rebuilt when the two largest outline-node "
     "displacements relative to the body sum to the skin (provably misses no contact). paper: not stated; random bodies wobble at up to 20 L/s, "
     "so it rebuilds every 2-4 steps; 0.5 or 1 measured no cheaper"},
    {"integrator_water", CFG_ENUM, "", "symplectic_euler", 0, 0,
     "symplectic_euler|rk4|backward_euler", F(integrator_water), 0,
     "integrator in water. paper: not stated; semi-implicit Euler is the default (docs/physics.md, "
     "work-precision)"},
    {"integrator_land", CFG_ENUM, "", "symplectic_euler", 0, 0,
     "symplectic_euler|rk4|backward_euler", F(integrator_land), 0,
     "integrator on land. paper: not stated; semi-implicit Euler (contact is not smooth, RK4 gains "
     "nothing)"},
    {"dt_safety", CFG_DOUBLE, "", "0.5", 0.01, 1, NULL, F(dt_safety), 0,
     "step = dt_safety x critical step of the body. paper: step not stated; 0.5 leaves room for "
     "drag and contact not in the estimate (~4.8 ms for a 64-mass body): rank correlation of "
     "distance with a converged reference 1.000 over 24 random bodies in water, and evolved "
     "swimmers change by 0.1-0.4 % at a quarter of the step (docs/physics.md, work-precision)"},
    {"dt_safety_land", CFG_DOUBLE, "", "0.35", 0.01, 1, NULL, F(dt_safety_land), 0,
     "dt_safety on land. paper: step not stated; 0.35, judged with [eval] land_step_spread 0.5 "
     "(a land stage's runs at 1, 0.75 and 0.5 of the step, scored by the smallest) on runs "
     "evolved with both (seeds 11-15, both orders, generation 99, bench convergence): the top "
     "20's land distances change between the run's step and a quarter of it by at worst "
     "27.4 %, the bound met in all 10 runs, at the cost of 0.25 with spread 0.1 (8 of 10) on "
     "the same genomes. Alone, with one run, it looked too long (champions evolved at 0.25 and "
     "re-scored at 0.35 had a 1e-9 L chaos floor of 6.9 % at worst, 0.09 % at 0.25; not tried "
     "in evolution), and 0.5 is too long with one run "
     "(champions' land distances changed by a median 5.7 %, worst 53 %, between 1/2 and 1/8 of "
     "its step, the coarse step scoring higher for 10 of 10) and with the median of 3 runs "
     "(median 4.9 %, worst 60 %; docs/physics.md)"},
    {"dt_fixed", CFG_DOUBLE, "s", "0", 0, 10, NULL, F(dt_fixed), 0,
     "force this step (0 = choose per body); a step above the body's limit is refused. paper: "
     "not stated"},
    {"dt_scale", CFG_DOUBLE, "", "1", 1e-6, 1, NULL, F(dt_scale), 0,
     "multiplies the step finally chosen (or dt_fixed): 1 runs at the run's own step; a convergence "
     "check re-scores at 0.5, 0.25, 0.125 (bench convergence, the champion step guard). paper: not "
     "stated"},
    {"dt_max", CFG_DOUBLE, "s", "0.01", 1e-7, 10, NULL, F(dt_max), 0,
     "largest step ever chosen. paper: not stated; 10 ms keeps actuation (>= 200 steps per "
     "period at period_min = 2 s) and contact resolved"},
    {"steps_per_period", CFG_INT, "", "20", 4, 10000, NULL, F(steps_per_period), 0,
     "the step is at most the shortest period / this. paper: not stated; 20 resolves a sine to "
     "~1 % amplitude error"},
    {"warmup", CFG_DOUBLE, "s", "1", 0, 1e4, NULL, F(warmup), 0,
     "amplitude ramps 0 -> A over this; distance counted after it. paper: 'a short warm-up', "
     "length not stated; 1 s lets a land body settle on the ground"},
    {"eval_time", CFG_DOUBLE, "s", "10", 0, 1e5, NULL, F(eval_time), 0,
     "evaluation after the warm-up. paper: not stated; 10 s is 5 cycles of the fastest period "
     "and 1.25 of the slowest (docs/benchmarks.md gives the cost of a life by body size)"},
    {"disc_k", CFG_DOUBLE, "M/s^2", "50", 0, 1e9, NULL, F(disc_k), 0,
     "development: spring constant between neighbouring discs. paper: not stated; soft (relaxes "
     "in ~0.2 s) and stable at disc_dt"},
    {"disc_c", CFG_DOUBLE, "M/s", "1", 0, 1e9, NULL, F(disc_c), 0,
     "development: damping along disc springs. paper: not stated"},
    {"disc_viscosity", CFG_DOUBLE, "M/s", "10", 0, 1e9, NULL, F(disc_viscosity), 0,
     "development: drag of the viscous medium per disc (implicit, unconditionally stable). paper: "
     "'fluid-like environment', value not stated; 10 overdamps the disc springs"},
    {"disc_dt", CFG_DOUBLE, "s", "0.05", 1e-6, 10, NULL, F(disc_dt), 0,
     "development: time per development step. paper: 600 steps per stage, step length not stated; "
     "0.05 s is stable for up to 8 neighbours at disc_k (checked in test_sim)"},
};
#undef F
const int sim_cfg_n_keys = (int)(sizeof sim_cfg_keys / sizeof sim_cfg_keys[0]);

void sim_params_default(SimParams *p)
{
    CfgSection sec = {"sim", sim_cfg_keys, sim_cfg_n_keys, p};
    CfgSet set = {&sec, 1, NULL};
    (void)cfg_set_defaults(&set, NULL); /* the table's defaults parse (test_sim checks) */
    cfg_set_release(&set);
}
