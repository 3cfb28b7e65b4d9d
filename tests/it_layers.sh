#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_layers.sh [BUILD] - tools/check-layers.sh: the repository keeps the
# include arrows, and each forbidden arrow, planted in a copy of the
# sources, is reported as one line naming the file and the include.
# (BUILD is not used: the check reads sources only.)
set -u
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/.." && pwd)
# shellcheck source=SCRIPTDIR/lib.sh
source "$here/lib.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
check=$top/tools/check-layers.sh

repository_keeps_the_arrows() {
    local out
    out=$(bash "$check" "$top" 2>&1) || { echo "$out"; return 1; }
    [ -z "$out" ] || { echo "    exit 0 but printed: $out"; return 1; }
}

# A copy of the layers' sources to plant includes in.
fresh_copy() {
    rm -rf "$tmp/src"
    mkdir -p "$tmp/src"
    (cd "$top" && cp -r common worker master render app bench "$tmp/src/")
}

# expect_refused FILE INCLUDE PATTERN: FILE gets `#include "INCLUDE"`; the
# check must exit 1 with exactly one line naming FILE and INCLUDE.
expect_refused() {
    local file=$1 inc=$2 out rc
    fresh_copy
    printf '#include "%s"\n' "$inc" >>"$tmp/src/$file"
    out=$(bash "$check" "$tmp/src" 2>&1)
    rc=$?
    if [ $rc != 1 ] || [ "$(printf '%s\n' "$out" | wc -l)" != 1 ] ||
        ! grep -qF "$file:" <<<"$out" || ! grep -qF "\"$inc\"" <<<"$out"; then
        echo "    $file + $inc: exit $rc, expected 1 and one line naming both; got: $out"
        return 1
    fi
}

expect_allowed() {
    local file=$1 inc=$2 out
    fresh_copy
    printf '#include "%s"\n' "$inc" >>"$tmp/src/$file"
    out=$(bash "$check" "$tmp/src" 2>&1) || { echo "    $file + $inc refused: $out"; return 1; }
}

master_must_not_include_worker() { expect_refused master/sched.c worker/sim/sim.h; }
worker_must_not_include_master() { expect_refused worker/body/body.h master/neat/neat.h; }
common_includes_only_common() {
    expect_refused common/rng.c worker/develop/dev.h && expect_refused common/ckpt.h master/master.h
}
core_must_not_include_render_app_bench() {
    expect_refused worker/sim/world.c render/render.h && expect_refused master/master.c app/app.h &&
        expect_refused common/log.c bench/bench.h
}
render_must_not_include_app_or_bench() {
    expect_refused render/render_life.c app/app.h && expect_refused render/render.h bench/bench_util.h
}
bench_includes_only_app_config_loading() {
    expect_refused bench/bench_physics.c app/cmd.h && expect_allowed bench/bench_physics.c app/app.h
}
only_main_dispatches_benches() {
    expect_refused app/cmd_eval.c bench/bench.h && expect_allowed app/main.c bench/bench_util.h
}
parent_paths_are_refused() { expect_refused master/sched.c ../worker/sim/sim.h; }

it_check repository_keeps_the_arrows repository_keeps_the_arrows
it_check master_must_not_include_worker master_must_not_include_worker
it_check worker_must_not_include_master worker_must_not_include_master
it_check common_includes_only_common common_includes_only_common
it_check core_must_not_include_render_app_bench core_must_not_include_render_app_bench
it_check render_must_not_include_app_or_bench render_must_not_include_app_or_bench
it_check bench_includes_only_app_config_loading bench_includes_only_app_config_loading
it_check only_main_dispatches_benches only_main_dispatches_benches
it_check parent_paths_are_refused parent_paths_are_refused
it_summary
