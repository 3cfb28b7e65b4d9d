#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_bench.sh BUILD - the benchmarks that judge the model: bench convergence
# (re-scoring a checkpoint's best genomes at finer steps) and bench scaling
# (best distance against body size). They are not timed here: only their
# inputs, outputs and refusals are checked.
set -u
build=${1:-build}
bin=$build/metamorph
here=$(cd "$(dirname "$0")" && pwd)
source "$here/lib.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

run_tiny() { [ -f "$tmp/run/checkpoint.h5" ] || "$bin" evolve configs/tiny.ini --out "$tmp/run" --quiet >/dev/null; }

convergence_refuses_foreign_file() {
    printf 'not a checkpoint\n' > "$tmp/foreign.h5"
    it_expect_fail 2 "foreign.h5: .*not a metamorph checkpoint" "$bin" bench convergence "$tmp/foreign.h5"
}
convergence_refuses_bad_flag() {
    run_tiny || return 1
    it_expect_fail 2 "^metamorph: bench convergence: --top 0: expected an integer in 1\.\.300$" \
        "$bin" bench convergence "$tmp/run/checkpoint.h5" --top 0
}
# Every stage gets its four step rows, the acceptance row and the chaos
# floor; the CSV has one row per genome and step plus one per nudge, and
# re-scoring at the run's own step (x1) reproduces the checkpoint's scores
# bit for bit (the bench scores the way the run scores).
convergence_reports_every_stage() {
    run_tiny || return 1
    local out
    out=$("$bin" bench convergence "$tmp/run/checkpoint.h5" --top 3 --nudges 2 --csv "$tmp/cv.csv") || return 1
    for s in 1 2; do
        [ "$(grep -c "^stage $s .* vs x0.125: median" <<<"$out")" = 3 ] || { echo "    stage $s rows missing: $out"; return 1; }
        grep -q "^stage $s .* default_vs_quarter: median" <<<"$out" || return 1
        grep -q "^stage $s .* nudged (chaos floor): median" <<<"$out" || return 1
    done
    [ "$(head -1 "$tmp/cv.csv")" = "genome_id,rank,fitness,run,step_factor,nudge,d1,d2,flags" ] || return 1
    [ "$(tail -n +2 "$tmp/cv.csv" | wc -l)" = 18 ] || { echo "    expected 3 x (4 + 2) rows"; return 1; }
    /usr/bin/python3 - "$tmp/run/checkpoint.h5" "$tmp/cv.csv" <<'EOF' || return 1
import csv, sys, h5py
p = h5py.File(sys.argv[1], "r")["population"]
want = {int(i): (d1, d2) for i, d1, d2 in zip(p["genome_id"][:], p["d1"][:], p["d2"][:])}
rows = [r for r in csv.DictReader(open(sys.argv[2])) if r["run"] == "step" and r["step_factor"] == "1"]
bad = [r["genome_id"] for r in rows if (float(r["d1"]), float(r["d2"])) != want[int(r["genome_id"])]]
if len(rows) != 3 or bad:
    sys.exit(f"    re-scored at x1 differs from the checkpoint for genomes {bad}")
EOF
}
# --genomes: the rows are measured on the bodies the checkpoint's best
# genomes develop (each scene's own stage), and a foreign file is refused.
workprecision_measures_evolved_bodies() {
    run_tiny || return 1
    local out
    out=$("$bin" bench workprecision --genomes "$tmp/run/checkpoint.h5" --bodies 12 --scene land \
        --integrator symplectic_euler --csv "$tmp/wp.csv") || return 1
    grep -qE '^land: [0-9]+ evolved bodies' <<<"$out" || { echo "    $out"; return 1; }
    [ "$(grep -c '^land,symplectic_euler,' "$tmp/wp.csv")" = 8 ] || { cat "$tmp/wp.csv"; return 1; }
    printf 'not a checkpoint\n' > "$tmp/foreign.h5"
    it_expect_fail 2 "foreign.h5: .*not a metamorph checkpoint" "$bin" bench workprecision --genomes "$tmp/foreign.h5"
}
scaling_writes_issue_columns() {
    local out
    out=$("$bin" bench scaling --scene water --csv "$tmp/sc.csv") || return 1
    [ "$(head -1 "$tmp/sc.csv")" = "scene,cells,best_distance,best_period,best_waves,n_strain,n_nonfinite" ] || return 1
    [ "$(grep -c '^water,' "$tmp/sc.csv")" = 6 ] || return 1
    tail -1 <<<"$out" | grep -qE '^alpha_water=[-0-9.]+ alpha_land=nan land_over_water=nan$' ||
        { echo "    last line: $(tail -1 <<<"$out")"; return 1; }
}
# The calibration benchmarks at the defaults show what the constants were
# chosen for (every body driven below its resonance, a fold unfolds), and
# can show the opposite: at k_area 2000 the fold stays, at k_spring 1000
# the largest body's bending period exceeds period_min.
# The impact benchmark's simulated collisions agree with its energy
# balance: a node slower than the printed pass speed stops short of the
# edge, a faster one goes through (speeds within 5 % of it not judged).
impact_agrees() {
    local v_pass
    v_pass=$(sed -n 's/.*stops it within the radius up to \([0-9.]*\) L\/s$/\1/p' <<<"$1")
    [ -n "$v_pass" ] || { echo "no impact line in: $1"; return 1; }
    awk -v vp="$v_pass" '/^ +[0-9.]+ +[0-9.]+ +(yes|no)$/ {
            n++
            if ($1 < 0.95 * vp && $3 != "no") bad = bad " " $1
            if ($1 > 1.05 * vp && $3 != "yes") bad = bad " " $1
        }
        END { if (n != 8 || bad != "") { print "impact rows " n ", against the pass speed " vp ":" bad; exit 1 } }' <<<"$1"
}
calibrate_reports_the_benchmarks() {
    local out
    out=$("$bin" bench calibrate --csv "$tmp/cal.csv") || return 1
    grep -q "every body is driven below its resonance" <<<"$out" || { echo "$out"; return 1; }
    grep -q ": unfolds$" <<<"$out" || { echo "$out"; return 1; }
    [ "$(head -1 "$tmp/cal.csv")" = "benchmark,body,cells,quantity,value" ] || return 1
    [ "$(grep -c '^ringdown,' "$tmp/cal.csv")" = 6 ] && [ "$(grep -c '^sag,' "$tmp/cal.csv")" = 18 ] &&
        [ "$(grep -c '^fold,' "$tmp/cal.csv")" = 1 ] || { cat "$tmp/cal.csv"; return 1; }
    [ "$(grep -c '^impact,' "$tmp/cal.csv")" = 9 ] || { cat "$tmp/cal.csv"; return 1; }
    impact_agrees "$out" || return 1
    impact_agrees "$("$bin" bench calibrate --set sim.k_collide=2000)" || return 1
    out=$("$bin" bench calibrate --set sim.k_area=2000 --set sim.k_spring=1000 --set sim.period_min=1) || return 1
    grep -q "driven at or above their resonance" <<<"$out" || { echo "$out"; return 1; }
    out=$("$bin" bench calibrate --set sim.k_area=2000) || return 1
    grep -q ": stays folded$" <<<"$out" || { echo "$out"; return 1; }
}
scaling_refuses_bad_flag() {
    it_expect_fail 2 "bench scaling: unknown argument '--sizes'" "$bin" bench scaling --sizes 8
}

it_check test_bench_convergence_refuses_foreign_file convergence_refuses_foreign_file
it_check test_bench_convergence_refuses_bad_flag convergence_refuses_bad_flag
it_check test_bench_convergence_reports_every_stage convergence_reports_every_stage
it_check test_bench_workprecision_measures_evolved_bodies workprecision_measures_evolved_bodies
it_check test_bench_scaling_writes_issue_columns scaling_writes_issue_columns
it_check test_bench_scaling_refuses_bad_flag scaling_refuses_bad_flag
it_check test_bench_calibrate_reports_the_benchmarks calibrate_reports_the_benchmarks
it_summary
