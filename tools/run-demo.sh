#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# run-demo.sh BIN OUTDIR - `make run`: evolve configs/demo.ini under mpirun
# on the local cores, then render the champion (when `metamorph render` is
# built: pictures, frames, larva.mp4, adult.mp4, gait.gif) and say where
# everything is.
#   An OUTDIR holding a finished demo is kept as it is; an unfinished one
#   (killed, or stopped by a signal: exit 99) is resumed. Nothing is
#   overwritten.
set -u
bin=${1:?usage: run-demo.sh BIN OUTDIR}
out=${2:?usage: run-demo.sh BIN OUTDIR}
here=$(cd "$(dirname "$0")" && pwd)
cfg=$here/../configs/demo.ini
# shellcheck source=mpi-env.sh
source "$here/mpi-env.sh"
cores=$(nproc 2>/dev/null || echo 2)
ranks=$((cores + 1)) # one worker per core; the master mostly waits (no busy polling)
want=$(awk -F= '/^\[/ {s = $0} s == "[run]" && $1 ~ /generations/ {split($2, a, ";"); gsub(/ /, "", a[1]); print a[1]}' "$cfg")

mkdir -p "$out"
resume=()
have=""
finished=0
if [ -f "$out/checkpoint.h5" ] || [ -f "$out/checkpoint.prev.h5" ]; then
    have=$("$bin" inspect "$out/checkpoint.h5" 2>/dev/null | awk '$1 == "generations" {print $2}')
    if [ -n "$have" ] && [ -n "$want" ] && [ "$have" -ge "$want" ]; then
        echo "demo: $out already holds the finished demo (generation $have): kept; remove it to run again"
        finished=1
    else
        echo "demo: resuming $out (generation ${have:-?} of $want)"
        resume=(--resume)
    fi
fi
if [ $finished = 0 ]; then
    echo "demo: mpirun -n $ranks $bin evolve configs/demo.ini --out $out ${resume[*]}"
    mpirun -n "$ranks" "$bin" evolve "$cfg" --out "$out" "${resume[@]}"
    rc=$?
    if [ $rc = 99 ]; then
        echo "demo: stopped by a signal after a checkpoint; \`make run\` again resumes it"
        exit 99
    elif [ $rc != 0 ]; then
        echo "demo: evolve failed (exit $rc)" >&2
        exit $rc
    fi
fi

pics=$out/render
if "$bin" render --help >/dev/null 2>&1; then
    # up to date: rendered after the last checkpoint, and with the videos
    # when ffmpeg is there to make them (a folder from before they existed
    # is drawn again)
    if [ -d "$pics" ] && [ "$pics" -nt "$out/checkpoint.h5" ] &&
        { [ -s "$pics/gait.gif" ] || ! command -v ffmpeg >/dev/null; }; then
        echo "demo: pictures in $pics are up to date: kept"
    else
        mkdir -p "$pics"
        "$bin" render "$out/checkpoint.h5" --genome best --out "$pics" ||
            echo "demo: rendering failed (the run itself is fine)" >&2
        touch "$pics"
    fi
else
    pics=""
    echo "demo: no pictures: $("$bin" render --help 2>&1 | head -n 1)"
fi

echo
echo "demo results:"
echo "  checkpoint + history : $out/checkpoint.h5   ($bin inspect $out/checkpoint.h5)"
echo "  timings              : $out/timings.csv"
[ -n "$pics" ] && echo "  champion pictures    : $pics/"
if [ -n "$pics" ]; then
    [ -s "$pics/larva.mp4" ] && echo "  larva video          : $pics/larva.mp4"
    [ -s "$pics/adult.mp4" ] && echo "  adult video          : $pics/adult.mp4"
    [ -s "$pics/gait.gif" ] && echo "  gait, looping GIF    : $pics/gait.gif"
fi
echo "  champion genome      : $bin export $out/checkpoint.h5 --out champion.genome"
"$bin" inspect "$out/checkpoint.h5" | sed 's/^/  /'
