#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# compare-outputs.sh OLD_BIN NEW_BIN [DIR] - does a change alter any output?
#
# Runs two builds of metamorph on the same inputs and compares what they
# write, for changes that promise "nothing changes in behaviour" (moves,
# splits, refactors):
#   evolve configs/tiny.ini and configs/demo.ini --generations 3, at 1 and
#     3 ranks: checkpoint.h5 and checkpoint.prev.h5 with cmp; when the
#     bytes differ, h5diff on every object plus the root attributes except
#     git_rev (the revision is the one thing that may differ); the
#     deterministic columns of timings.csv;
#   render of OLD's demo checkpoint and of docs/render/genome-12.genome:
#     every PNG, SVG, frame and render.txt with cmp;
#   eval of that genome and of bench eval's largest genome (every line but
#     `seconds`); export, inspect (but the git revision) and config;
#   bench physics, develop, eval, workprecision (water and land), xor,
#     scaling (tiny, water) and convergence (OLD's tiny checkpoint): their
#     non-timing columns and lines.
# DIR (default: a temporary folder, removed at the end) keeps each side's
# outputs in DIR/old and DIR/new; OLD's outputs are reused when
# DIR/old/.bin holds OLD_BIN's sha256. Prints one line per comparison and
# "compare: N same, N differ"; exits 1 when anything differs, 2 on usage.
# Runs from the repository this script is in (its configs/ and docs/).
set -u
if [ $# -lt 2 ]; then
    echo "usage: tools/compare-outputs.sh OLD_BIN NEW_BIN [DIR]" >&2
    exit 2
fi
old_bin=$(realpath "$1")
new_bin=$(realpath "$2")
for b in "$old_bin" "$new_bin"; do
    [ -x "$b" ] || { echo "compare-outputs: $b: not an executable" >&2; exit 2; }
done
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here" || exit 2
# shellcheck source=SCRIPTDIR/mpi-env.sh
source tools/mpi-env.sh
if [ $# -ge 3 ]; then
    dir=$(realpath -m "$3")
    mkdir -p "$dir"
else
    dir=$(mktemp -d)
    trap 'rm -rf "$dir"' EXIT
fi

# produce SIDE BIN: every output of one build into $dir/SIDE
produce() {
    local side=$1 bin=$2 o
    o=$dir/$side
    rm -rf "$o"
    mkdir -p "$o"
    local g=docs/render/genome-12.genome
    "$bin" evolve configs/tiny.ini --out "$o/tiny1" --quiet >/dev/null 2>&1
    timeout -k 5 300 mpirun -n 3 "$bin" evolve configs/tiny.ini --out "$o/tiny3" --quiet >/dev/null 2>&1
    "$bin" evolve configs/demo.ini --out "$o/demo1" --generations 3 --quiet >/dev/null 2>&1
    timeout -k 5 300 mpirun -n 3 "$bin" evolve configs/demo.ini --out "$o/demo3" --generations 3 \
        --quiet >/dev/null 2>&1
    # render the same input with both: OLD's checkpoint
    local ck=$dir/old/demo1/checkpoint.h5
    [ "$side" = old ] && ck=$o/demo1/checkpoint.h5
    "$bin" render "$ck" --out "$o/render_ckpt" --no-video 2>&1 | sed "s|$o|DIR|g" >"$o/render_ckpt.out"
    "$bin" render --genome-file "$g" --config configs/demo.ini --out "$o/render_file" --no-video \
        2>&1 | sed "s|$o|DIR|g" >"$o/render_file.out"
    "$bin" export "$ck" --out "$o/best.genome" >/dev/null 2>&1
    "$bin" inspect "$ck" 2>&1 | grep -v '^git revision' >"$o/inspect.txt"
    "$bin" config configs/demo.ini --dump >"$o/config_dump.txt" 2>&1
    "$bin" config configs/demo.ini --hash >"$o/config_hash.txt" 2>&1
    "$bin" config --markdown >"$o/config_markdown.txt" 2>&1
    "$bin" eval configs/demo.ini --genome "$g" 2>&1 | grep -v '^seconds=' >"$o/eval_file.txt"
    "$bin" eval configs/paper-land2water.ini --genome "$g" 2>&1 | grep -v '^seconds=' >"$o/eval_l2w.txt"
    "$bin" bench physics --repeats 1 --csv "$o/physics.csv" >/dev/null 2>&1
    "$bin" bench develop --reps 1 --csv "$o/develop.csv" >/dev/null 2>&1
    "$bin" bench eval --genomes 8 --repeat 1 --csv "$o/eval.csv" --write-best "$o/eval_best.genome" \
        >"$o/eval.txt" 2>&1
    "$bin" eval configs/demo.ini --genome "$dir/old/eval_best.genome" 2>&1 | grep -v '^seconds=' \
        >"$o/eval_best.txt"
    "$bin" bench workprecision --scene water --bodies 3 --side 4 --csv "$o/wp_water.csv" >/dev/null 2>&1
    "$bin" bench workprecision --scene land --bodies 3 --side 4 --csv "$o/wp_land.csv" >/dev/null 2>&1
    "$bin" bench xor --runs 5 >"$o/xor.txt" 2>&1
    "$bin" bench scaling configs/tiny.ini --scene water --csv "$o/scaling.csv" >"$o/scaling.txt" 2>&1
    "$bin" bench convergence "$dir/old/tiny1/checkpoint.h5" --top 3 --nudges 2 --csv "$o/convergence.csv" \
        >"$o/convergence.txt" 2>&1
    sha256sum <"$bin" >"$o/.bin"
}

if [ "$(cat "$dir/old/.bin" 2>/dev/null)" != "$(sha256sum <"$old_bin")" ]; then
    echo "compare-outputs: running $old_bin"
    produce old "$old_bin"
fi
echo "compare-outputs: running $new_bin"
produce new "$new_bin"

same=0
differ=0
report() { # ok(0/1) what
    if [ "$1" = 0 ]; then
        same=$((same + 1))
        echo "  same     $2"
    else
        differ=$((differ + 1))
        echo "  DIFFERS  $2"
    fi
}

# Root attributes of an HDF5 file but git_rev, as h5dump prints them.
root_attrs() {
    h5dump -A -g / "$1" 2>&1 | awk '/^   ATTRIBUTE "git_rev"/ {skip = 1} skip && /^   }$/ {skip = 0; next} !skip'
}

cmp_h5() { # a b label
    if [ ! -f "$1" ] || [ ! -f "$2" ]; then
        report 1 "$3 (missing)"
    elif cmp -s "$1" "$2"; then
        report 0 "$3 (bytes)"
    elif h5diff --exclude-attribute / "$1" "$2" >/dev/null 2>&1 &&
        diff <(root_attrs "$1" | tail -n +2) <(root_attrs "$2" | tail -n +2) >/dev/null; then
        report 0 "$3 (h5diff, git_rev aside)"
    else
        report 1 "$3"
    fi
}

cmp_file() { # a b label
    if [ -f "$1" ] && [ -f "$2" ] && cmp -s "$1" "$2"; then
        report 0 "$3"
    else
        report 1 "$3"
    fi
}

cmp_cols() { # a b cols label: the CSV columns cols (cut -f list) of both
    if [ -f "$1" ] && [ -f "$2" ] && [ -s "$1" ] &&
        cmp -s <(cut -d, -f"$3" "$1") <(cut -d, -f"$3" "$2"); then
        report 0 "$4 (columns $3)"
    else
        report 1 "$4 (columns $3)"
    fi
}

cmp_tree() { # a b label: every file of two folders, by name and bytes
    if [ -d "$1" ] && [ -d "$2" ] && diff -r -q "$1" "$2" >/dev/null; then
        report 0 "$3 ($(find "$1" -type f | wc -l) files)"
    else
        report 1 "$3"
    fi
}

O=$dir/old
N=$dir/new
echo "compare-outputs: $O vs $N"
for run in tiny1 tiny3 demo1 demo3; do
    cmp_h5 "$O/$run/checkpoint.h5" "$N/$run/checkpoint.h5" "evolve $run checkpoint.h5"
    [ -f "$O/$run/checkpoint.prev.h5" ] &&
        cmp_h5 "$O/$run/checkpoint.prev.h5" "$N/$run/checkpoint.prev.h5" "evolve $run checkpoint.prev.h5"
    cmp_cols "$O/$run/timings.csv" "$N/$run/timings.csv" 1,3,8 "evolve $run timings.csv"
done
cmp_h5 "$N/tiny1/checkpoint.h5" "$N/tiny3/checkpoint.h5" "new: tiny 1 rank == 3 ranks"
cmp_tree "$O/render_ckpt" "$N/render_ckpt" "render checkpoint"
cmp_tree "$O/render_file" "$N/render_file" "render genome file"
cmp_file "$O/render_ckpt.out" "$N/render_ckpt.out" "render checkpoint stdout"
cmp_file "$O/render_file.out" "$N/render_file.out" "render genome file stdout"
cmp_file "$O/best.genome" "$N/best.genome" "export best"
for f in inspect.txt config_dump.txt config_hash.txt config_markdown.txt eval_file.txt eval_l2w.txt eval_best.txt xor.txt; do
    cmp_file "$O/$f" "$N/$f" "$f"
done
cmp_file "$O/eval_best.genome" "$N/eval_best.genome" "bench eval --write-best"
cmp_cols "$O/physics.csv" "$N/physics.csv" 1-4,8,17 "bench physics"
cmp_cols "$O/develop.csv" "$N/develop.csv" 1-4 "bench develop"
cmp_cols "$O/eval.csv" "$N/eval.csv" 1,2,6 "bench eval"
if cmp -s <(grep -E '^searched|^the largest|^triangulations' "$O/eval.txt") \
    <(grep -E '^searched|^the largest|^triangulations' "$N/eval.txt"); then
    report 0 "bench eval search and largest genome lines"
else
    report 1 "bench eval search and largest genome lines"
fi
cmp_cols "$O/wp_water.csv" "$N/wp_water.csv" 1-5,7-12 "bench workprecision water"
cmp_cols "$O/wp_land.csv" "$N/wp_land.csv" 1-5,7-12 "bench workprecision land"
cmp_file "$O/scaling.csv" "$N/scaling.csv" "bench scaling csv"
cmp_file "$O/scaling.txt" "$N/scaling.txt" "bench scaling table"
cmp_file "$O/convergence.csv" "$N/convergence.csv" "bench convergence csv"
cmp_file "$O/convergence.txt" "$N/convergence.txt" "bench convergence table"
echo "compare: $same same, $differ differ"
[ $differ = 0 ]
