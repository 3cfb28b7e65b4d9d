#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# study.sh OUT [--baselines] [--seeds A-B] [--ranks N] [--generations G] [--bin BIN] [--set K=V]...
#
# The reduced replicate study: both scenarios (configs/study-water2land.ini,
# configs/study-land2water.ini: the paper's settings, population 300, 200
# generations) for each seed A..B (default 1-4), one run after another
# under mpirun on this machine (N ranks, default cores + 1: one worker per
# core, the master mostly waits), then tools/figures.py on the lot.
# --baselines adds the comparison of docs/baselines.md: after both
# scenarios, for each seed, the water and land specialists, the generalist
# and the nsga2 metamorphs (configs/study-METHOD.ini for METHOD = water,
# land, generalist, water2land-nsga2, land2water-nsga2, in OUT/METHOD/),
# each specialist's final champion scored in the other environment once its
# run is finished (tools/cross_score.py: cross_score.csv and
# cross_score.genome beside its checkpoint), and figures.py --compare
# (compare_distances.png / .csv / .md, the cross scores marked "cross").
#
#   OUT/<scenario>/seed-<n>/     each run's folder (checkpoint.h5, timings.csv)
#   OUT/figures/                 Figs. 6-9, size ratio, series.csv, final_stats.*
#   OUT/study.log                one line per run: start, end, wall seconds,
#                                ranks, core-seconds (wall x ranks) and the
#                                workers' evaluation CPU seconds
#
# Resumable: a run whose checkpoint has reached its target generation is
# kept as it is, an unfinished one is resumed (--resume), so the study can
# be done in several sittings; starting it again after it finished only
# redraws the figures. --generations G runs (or extends) every run to G
# instead of the configs' 200; --set K=V (repeatable) is passed to every
# run, the same at each sitting (a resume checks the config hash). Nothing
# already on disk is overwritten (a cross score of an earlier generation is
# replaced by the extended run's). figures.py and cross_score.py run under
# Debian's /usr/bin/python3 when there is one, else the python3 on PATH
# ($PYTHON overrides both).
set -u
here=$(cd "$(dirname "$0")" && pwd)
usage="usage: tools/study.sh OUT [--baselines] [--seeds A-B] [--ranks N] [--generations G] [--bin BIN] [--set K=V]..."
out=""
seeds=1-4
ranks=$(($(nproc 2>/dev/null || echo 2) + 1))
gens=""
bin=$here/../build/metamorph
sets=()
methods="water2land land2water"
compare=()
while [ $# -gt 0 ]; do
    case $1 in
    --seeds) seeds=${2:-}; shift 2 ;;
    --ranks) ranks=${2:-}; shift 2 ;;
    --generations) gens=${2:-}; shift 2 ;;
    --bin) bin=${2:-}; shift 2 ;;
    --set) sets+=(--set "${2:-}"); shift 2 ;;
    --baselines) methods="water2land land2water water land generalist water2land-nsga2 land2water-nsga2"
                 compare=(--compare); shift ;;
    -*) echo "study.sh: unknown option '$1' ($usage)" >&2; exit 2 ;;
    *) if [ -n "$out" ]; then echo "study.sh: one OUT only, got '$out' and '$1' ($usage)" >&2; exit 2; fi
       out=$1; shift ;;
    esac
done
[ -n "$out" ] || { echo "study.sh: which OUT folder? ($usage)" >&2; exit 2; }
if ! [[ $seeds =~ ^([0-9]+)-([0-9]+)$ ]] || [ "${BASH_REMATCH[1]}" -gt "${BASH_REMATCH[2]}" ]; then
    echo "study.sh: --seeds '$seeds': expected A-B with A <= B (e.g. 1-4)" >&2
    exit 2
fi
s0=${BASH_REMATCH[1]}
s1=${BASH_REMATCH[2]}
[[ $ranks =~ ^[0-9]+$ ]] && [ "$ranks" -ge 2 ] ||
    { echo "study.sh: --ranks '$ranks': expected an integer >= 2 (one master, one or more workers)" >&2; exit 2; }
[ -z "$gens" ] || [[ $gens =~ ^[1-9][0-9]*$ ]] ||
    { echo "study.sh: --generations '$gens': expected a positive integer" >&2; exit 2; }
[ -x "$bin" ] || { echo "study.sh: $bin: no metamorph binary (run make, or give --bin)" >&2; exit 2; }
# shellcheck source=mpi-env.sh
source "$here/mpi-env.sh"
py=${PYTHON:-python3}
[ -n "${PYTHON:-}" ] || [ ! -x /usr/bin/python3 ] || py=/usr/bin/python3
mkdir -p "$out" || exit 2
log=$out/study.log

generation_of() { # checkpoint -> its generation, or nothing
    "$bin" inspect "$1" 2>/dev/null | awk '$1 == "generations" {print $2; exit}'
}
target_of() { # config -> [run] generations
    awk -F= '/^\[/ {s = $0} s == "[run]" && $1 ~ /^generations/ {split($2, a, ";"); gsub(/ /, "", a[1]); print a[1]}' "$1"
}

cross() { # METHOD DIR: a finished specialist run's champion in the other environment
    case $1 in water | land) ;; *) return 0 ;; esac
    "$py" "$here/cross_score.py" "$2/checkpoint.h5" --bin "$bin" ||
        { echo "study: $1 seed $seed: no cross score (the line above says why)" >&2; failed=1; }
}

failed=0
for seed in $(seq "$s0" "$s1"); do
    for sc in $methods; do
        cfg=$here/../configs/study-$sc.ini
        want=${gens:-$(target_of "$cfg")}
        dir=$out/$sc/seed-$seed
        mkdir -p "$dir" || exit 2
        resume=()
        if [ -f "$dir/checkpoint.h5" ] || [ -f "$dir/checkpoint.prev.h5" ]; then
            have=$(generation_of "$dir/checkpoint.h5")
            if [ -n "$have" ] && [ "$have" -ge "$want" ]; then
                echo "study: $sc seed $seed finished (generation $have of $want): kept"
                cross "$sc" "$dir"
                continue
            fi
            echo "study: $sc seed $seed: resuming at generation ${have:-?} of $want"
            resume=(--resume)
        else
            echo "study: $sc seed $seed: starting (target generation $want)"
        fi
        t0=$(date +%s)
        start=$(date -u +%FT%TZ)
        mpirun -n "$ranks" "$bin" evolve "$cfg" --out "$dir" --seed "$seed" --generations "$want" \
            --quiet "${sets[@]}" "${resume[@]}" >>"$dir/evolve.log" 2>&1
        rc=$?
        wall=$(($(date +%s) - t0))
        cpu=$(awk -F, 'NR > 1 {s += $5} END {printf "%.3f", s}' "$dir/timings.csv" 2>/dev/null)
        echo "$sc seed=$seed start=$start wall_s=$wall ranks=$ranks core_s=$((wall * ranks)) eval_cpu_s_total=$cpu exit=$rc${resume:+ (resumed)}" >>"$log"
        if [ $rc != 0 ]; then
            echo "study: $sc seed $seed stopped with exit $rc (see $dir/evolve.log); run study.sh again to resume" >&2
            failed=1
        else
            cross "$sc" "$dir"
        fi
    done
done
[ $failed = 0 ] || exit 1
"$py" "$here/figures.py" "$out" --out "$out/figures" "${compare[@]}" || exit 1
echo "study: figures in $out/figures, timings in $log"
