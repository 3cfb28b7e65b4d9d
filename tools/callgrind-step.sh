#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# callgrind-step.sh [BUILD_DIR] - instructions per locomotion step, counted
#
# Counts (valgrind --tool=callgrind) the instructions of one whole run
# (1 s warm-up + 10 s evaluation, defaults of that build) of the body that
# `metamorph bench physics` times in its last two lines: the 16 x 16
# jittered lattice, 256 masses, stream (1, 0, 16, BENCH). Only the scene
# steps are counted (--toggle-collect=sim_water_step / sim_land_step), and
# printed divided by the run's steps.
#
# The metamorph binary cannot run under valgrind (CGAL's start-up check of
# the FPU rounding mode fails there), so a small program written here is
# linked against BUILD_DIR's sim and common objects (default build/; for
# another revision, the folder tools/ab.sh built it in:
# ${TMPDIR:-/tmp}/metamorph-ab/SHA/build). It uses sim_params_default,
# sim_world_create, sim_build_lattice and sim_run_locomotion, which every
# revision since the step kernel's split has.
# Prints one line per scene: "SCENE: N instructions per step (S steps,
# state hash H)"; the hash (FNV-1a over x, y, vx, vy at the end) shows
# whether two builds computed the same run.
set -u
build=${1:-build}
obj=$build/obj
[ -d "$obj/worker/sim" ] && [ -d "$obj/common" ] || {
    echo "callgrind-step: $obj/worker/sim and $obj/common: not found (make -j2 build first)" >&2
    exit 2
}
src=$(cd "$build/.." && pwd)
command -v valgrind >/dev/null || { echo "callgrind-step: valgrind not found" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat >"$work/step.c" <<'EOF'
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/rng.h"
#include "worker/sim/sim.h"

int main(int argc, char **argv)
{
    SimScene scene = argc > 1 && strcmp(argv[1], "land") == 0 ? SIM_SCENE_LAND : SIM_SCENE_WATER;
    SimParams p;
    sim_params_default(&p);
    SimWorld *w = sim_world_create(SIM_MAX_NODES, NULL);
    if (!w)
        return 1;
    Rng r;
    rng_stream(&r, 1, 0, 16, RNG_PURPOSE_BENCH);
    sim_build_lattice(w, &p, 16, 16, 0.15, &r, NULL);
    SimRunResult res;
    if (sim_run_locomotion(w, scene, &p, NULL, &res, NULL))
        return 1;
    uint64_t h = 1469598103934665603ull;
    const double *arr[] = {w->px, w->py, w->vx, w->vy};
    for (int k = 0; k < 4; k++)
        for (int i = 0; i < w->n_nodes; i++) {
            uint64_t u;
            memcpy(&u, &arr[k][i], sizeof u);
            h = (h ^ u) * 1099511628211ull;
        }
    printf("%ld %016llx\n", (long)res.steps, (unsigned long long)h);
    sim_world_destroy(w);
    return 0;
}
EOF
ar rcs "$work/libsim.a" "$obj"/worker/sim/*.o "$obj"/common/*.o || exit 2
if ! cc -std=c11 -O2 -D_POSIX_C_SOURCE=200809L -I"$src" -o "$work/step" "$work/step.c" "$work/libsim.a" \
    -linih -lm 2>"$work/cc.log"; then
    echo "callgrind-step: linking against $obj failed:" >&2
    cat "$work/cc.log" >&2
    exit 2
fi
for scene in water land; do
    fn=sim_${scene}_step
    valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" --toggle-collect="$fn" "$work/step" "$scene" \
        >"$work/out" 2>"$work/vg" || { cat "$work/vg" >&2; exit 2; }
    ir=$(awk '/Collected :/ {print $4}' "$work/vg")
    read -r steps hash <"$work/out"
    echo "$scene: $((ir / steps)) instructions per step ($steps steps, state hash $hash)"
done
