#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# check-layers.sh [ROOT] - the include arrows between metamorph's layers
# (`make check-layers`, part of `make test`; needs only bash, grep, sed).
#
# Every #include of a C/C++ file under ROOT's (default: this repository's)
# common/ worker/ master/ render/ app/ bench/ is resolved to the folder it
# names ("worker/sim/sim.h" -> worker; a bare "dev.h" is its own folder's)
# and must point to a folder its own may use:
#   common  -> common                      (knows no other layer)
#   worker  -> common, worker              (never master)
#   master  -> common, master              (never worker)
#   render  -> common, worker, render      (never app or bench)
#   bench   -> common, worker, master, bench, and of app/ only app/app.h
#              (config loading)
#   app     -> everything; bench/ only from app/main.c (the dispatch)
# The same arrows decide what each static library links (Makefile).
# Prints one line per include that crosses a forbidden line, naming the
# file, the line and the include, and exits 1; exits 0 silently otherwise.
set -u
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root" || { echo "check-layers: $root: no such folder" >&2; exit 2; }

# allowed FROM_LAYER FILE INCLUDE TARGET_LAYER: 0 when the arrow is allowed
allowed() {
    local from=$1 file=$2 inc=$3 to=$4
    [ "$from" = "$to" ] && return 0
    case "$from:$to" in
    *:common) return 0 ;;
    worker:*) return 1 ;;
    master:*) return 1 ;;
    render:worker) return 0 ;;
    bench:worker | bench:master) return 0 ;;
    bench:app) [ "$inc" = app/app.h ] ;;
    app:worker | app:master | app:render) return 0 ;;
    app:bench) [ "$file" = app/main.c ] ;;
    *) return 1 ;;
    esac
}

layers="common worker master render app bench"
bad=0
# "FILE LINE INCLUDE" for every #include "x" or <x> of the layers' files
while read -r file line inc; do
    from=${file%%/*}
    case "$inc" in
    */*) to=${inc%%/*} ;;
    *) to=$from ;; # same folder (or a system header: not a layer)
    esac
    case "$inc" in
    ../* | */../*)
        echo "check-layers: $file:$line: #include \"$inc\": name the layer (no ../)"
        bad=1
        continue
        ;;
    esac
    case " $layers " in
    *" $to "*) ;;
    *) continue ;; # a system or package header
    esac
    if ! allowed "$from" "$file" "$inc" "$to"; then
        echo "check-layers: $file:$line: #include \"$inc\": $from/ must not include $to/"
        bad=1
    fi
done < <(for l in $layers; do
    [ -d "$l" ] && find "$l" -type f \( -name '*.c' -o -name '*.h' -o -name '*.cpp' -o -name '*.inl' \)
done | LC_ALL=C sort | xargs -r grep -nE '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]' /dev/null |
    sed -E 's/^([^:]*):([0-9]+):[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]([^>"]*)[>"].*/\1 \2 \3/')
exit $bad
