#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_eval.sh BUILD - `metamorph eval` from the command line: the key=value
# output, determinism across processes, genome files (write, read back,
# malformed), both scenario orders, bad flags (one line, exit 2), and a
# robustness subset of random genomes (bench eval --robust).
set -u
build=${1:-build}
bin=$build/metamorph
here=$(cd "$(dirname "$0")" && pwd)
source "$here/lib.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cfg=$here/../configs/tiny.ini
keys="d1 d2 fitness flags cells_larva cells_adult cells_added cells_removed cells_created seconds"

# the output without the clock line
stable() { grep -v '^seconds='; }

prints_keys_in_order() {
    "$bin" eval "$cfg" --random 7 --mutations 30 >"$tmp/out" || return 1
    local got
    got=$(head -10 "$tmp/out" | cut -d= -f1 | tr '\n' ' ')
    [ "$got" = "$keys " ] || { echo "    keys: $got"; return 1; }
    grep -qE '^fitness=[0-9.e+-]+$' "$tmp/out" && grep -qE '^flags=[0-9]+$' "$tmp/out"
}
same_genome_same_output() {
    "$bin" eval "$cfg" --random 11 --mutations 40 | stable >"$tmp/a" || return 1
    "$bin" eval "$cfg" --random 11 --mutations 40 | stable >"$tmp/b" || return 1
    cmp -s "$tmp/a" "$tmp/b" || { diff "$tmp/a" "$tmp/b"; return 1; }
    # another seed gives another genome (not a constant output)
    "$bin" eval "$cfg" --random 12 --mutations 40 | stable >"$tmp/c" || return 1
    ! cmp -s "$tmp/a" "$tmp/c"
}
genome_file_round_trip() {
    "$bin" eval "$cfg" --random 5 --mutations 50 --write-genome "$tmp/g.txt" | stable >"$tmp/a" || return 1
    grep -q '^metamorph-genome 1$' "$tmp/g.txt" || return 1
    "$bin" eval "$cfg" --genome "$tmp/g.txt" | stable >"$tmp/b" || return 1
    cmp -s "$tmp/a" "$tmp/b" || { diff "$tmp/a" "$tmp/b"; return 1; }
}
both_orders_run() {
    local a b
    a=$("$bin" eval "$cfg" --random 3 --mutations 20 --set eval.scenario=water2land) || return 1
    b=$("$bin" eval "$cfg" --random 3 --mutations 20 --set eval.scenario=land2water) || return 1
    grep -q '^scenario=water2land$' <<<"$a" && grep -q '^scenario=land2water$' <<<"$b" || return 1
    # same development in both orders: the cell counts agree
    [ "$(grep '^cells_' <<<"$a")" = "$(grep '^cells_' <<<"$b")" ] || return 1
    "$bin" eval "$cfg" --random 3 --set eval.scenario=land | grep -q '^scenario=land$'
}
# stageK_runs: the scene runs a stage made: 1 in water; on land every one
# of land_runs with land_agree 0, one with land_runs 1, and 2 or 3 at the
# defaults (the first two agreeing stop it)
prints_runs_made() {
    local g=$here/../docs/perf/genome-256.genome c=$here/../configs/study-water2land.ini out
    out=$("$bin" eval "$c" --genome "$g" --set eval.land_agree=0) || return 1
    grep -qx 'stage1_runs=1' <<<"$out" && grep -qx 'stage2_runs=3' <<<"$out" || { echo "$out" | grep _runs; return 1; }
    out=$("$bin" eval "$c" --genome "$g" --set eval.land_runs=5 --set eval.land_agree=0) || return 1
    grep -qx 'stage2_runs=5' <<<"$out" || { echo "$out" | grep _runs; return 1; }
    out=$("$bin" eval "$c" --genome "$g" --set eval.land_runs=1) || return 1
    grep -qx 'stage2_runs=1' <<<"$out" || { echo "$out" | grep _runs; return 1; }
    out=$("$bin" eval "$c" --genome "$g") || return 1
    grep -qxE 'stage2_runs=[23]' <<<"$out" || { echo "$out" | grep _runs; return 1; }
}
# [eval] stages: the paper's order written as a list is the same life bit
# for bit; a three-stage list prints scenario=stages; bad lists and both
# keys set are one line, exit 2
stages_lists() {
    local a b c
    a=$("$bin" eval "$cfg" --genome "$here/../docs/render/genome-12.genome" | stable) || return 1
    b=$("$bin" eval "$cfg" --genome "$here/../docs/render/genome-12.genome" \
        --set eval.stages="water:600, land:600" | stable) || return 1
    [ "$a" = "$b" ] || { diff <(echo "$a") <(echo "$b"); return 1; }
    c=$("$bin" eval "$cfg" --genome "$here/../docs/render/genome-12.genome" \
        --set eval.stages="water:600,land:600,water:600") || return 1
    grep -q '^scenario=stages$' <<<"$c" || return 1
    it_expect_fail 2 "^metamorph eval: --set: \[eval\] stages = 'water:600, sea:600': stage 2 'sea:600': unknown environment 'sea' \(expected water, land" \
        "$bin" eval "$cfg" --random 1 --set eval.stages="water:600, sea:600" || return 1
    it_expect_fail 2 "stage 1 'land:6x': expected STEPS an integer" \
        "$bin" eval "$cfg" --random 1 --set eval.stages=land:6x || return 1
    printf '[eval]\nscenario = land2water\nstages = land:600\n' >"$tmp/both.ini"
    it_expect_fail 2 "^metamorph eval: $tmp/both.ini: \[eval\] scenario = land2water and \[eval\] stages = 'land:600' are both set" \
        "$bin" eval "$tmp/both.ini" --random 1
}
bad_scenario_exits_2() {
    it_expect_fail 2 "eval.*scenario" "$bin" eval "$cfg" --random 1 --set eval.scenario=air
}
bad_flags_exit_2() {
    it_expect_fail 2 "^metamorph: eval: unknown argument '--frob' \(usage: metamorph eval CONFIG" "$bin" eval "$cfg" --frob || return 1
    it_expect_fail 2 "^metamorph: eval: missing CONFIG" "$bin" eval --random 1 || return 1
    it_expect_fail 2 "exactly one of --genome FILE and --random SEED" "$bin" eval "$cfg" || return 1
    it_expect_fail 2 "exactly one of" "$bin" eval "$cfg" --random 1 --genome "$tmp/g.txt" || return 1
    it_expect_fail 2 "^metamorph: eval: --random x1: expected an unsigned integer seed$" "$bin" eval "$cfg" --random x1 || return 1
    it_expect_fail 2 "^metamorph: eval: --random -3: expected an unsigned integer seed$" "$bin" eval "$cfg" --random -3 || return 1
    it_expect_fail 2 "^metamorph: eval: --mutations 12x: expected an integer in 0\.\.1000000$" "$bin" eval "$cfg" --random 1 --mutations 12x || return 1
    it_expect_fail 2 "eval: --mutations goes with --random" "$bin" eval "$cfg" --genome "$tmp/g.txt" --mutations 3 || return 1
    it_expect_fail 2 "^metamorph: eval: --genome needs a value \(a genome file\)$" "$bin" eval "$cfg" --genome || return 1
    it_expect_fail 2 "unexpected argument extra" "$bin" eval "$cfg" extra --random 1
}
bad_files_exit_2() {
    it_expect_fail 2 "$tmp/none.txt: cannot open" "$bin" eval "$cfg" --genome "$tmp/none.txt" || return 1
    printf 'metamorph-genome 1\nid 1\ninputs 6\noutputs 7\nnode 0 bias linear\n' >"$tmp/trunc.txt"
    it_expect_fail 2 "^metamorph eval: $tmp/trunc.txt:5: expected " "$bin" eval "$cfg" --genome "$tmp/trunc.txt" || return 1
    printf 'hello\n' >"$tmp/junk.txt"
    it_expect_fail 2 "junk.txt:1: expected 'metamorph-genome' record, found hello" "$bin" eval "$cfg" --genome "$tmp/junk.txt" || return 1
    # a well-formed genome of the wrong shape (2 inputs, 1 output)
    printf 'metamorph-genome 1\nid 1\ninputs 2\noutputs 1\nnode 0 bias linear\nnode 1 input linear\nnode 2 output sigmoid\nend\n' >"$tmp/shape.txt"
    it_expect_fail 2 "expected 6 inputs and 7 outputs, found 2 and 1" "$bin" eval "$cfg" --genome "$tmp/shape.txt" || return 1
    it_expect_fail 1 "cannot open config" "$bin" eval "$tmp/none.ini" --random 1
}
random_genomes_clean() {
    local n=60
    [ -n "${MM_SANITIZED:-}" ] && n=12
    local out
    out=$("$bin" bench eval "$cfg" --robust $n --mutations 60) || { echo "    $out"; return 1; }
    grep -q ": 0 failures, 0 non-finite or negative outputs" <<<"$out" || { echo "    $out"; return 1; }
}

it_check test_eval_prints_keys_in_order prints_keys_in_order
it_check test_eval_same_genome_same_output same_genome_same_output
it_check test_eval_genome_file_round_trip genome_file_round_trip
it_check test_eval_both_orders_run both_orders_run
it_check test_eval_prints_runs_made prints_runs_made
it_check test_eval_stages_lists stages_lists
it_check test_eval_bad_scenario_exits_2 bad_scenario_exits_2
it_check test_eval_bad_flags_exit_2 bad_flags_exit_2
it_check test_eval_bad_files_exit_2 bad_files_exit_2
it_check test_eval_random_genomes_clean random_genomes_clean
it_summary
