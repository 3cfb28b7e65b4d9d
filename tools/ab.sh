#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# ab.sh [OPTIONS] REV -- COMMAND... - is the working tree faster than REV?
#
# Builds REV (any git revision) in a scratch folder of its own (git
# archive into a temporary directory, its own build/; kept by commit in
# ${AB_CACHE:-${TMPDIR:-/tmp}/metamorph-ab}/SHA so a second comparison
# against the same REV builds nothing), brings the working tree's
# build/metamorph up to date (make -j2 build), then runs COMMAND with
# REV's binary and with the working tree's alternately, OLD NEW OLD NEW
# ..., RUNS times each (default 5, at least 5), from the working tree's
# top folder. The binary goes into COMMAND where a word contains {bin};
# with no {bin}, a first word build/metamorph (or metamorph) is replaced.
#
# Prints, for each side, the min and median over its runs of the wall
# time and of the CPU time (user + sys of the command and its children),
# and the ratios NEW/OLD of both (below 1: the working tree is faster).
# Shared machines drift: the min is the figure to quote; min and median
# come from the same interleaved runs, so a drift hits both sides alike.
#
# Options:
#   --runs N       runs of each side (>= 5; default 5)
#   --metric CMD   also a figure the command prints: CMD reads one run's
#                  stdout and prints one number (e.g. a row of a
#                  benchmark's table: --metric "awk '\$2==256{print \$7}'");
#                  its min, median and ratio are printed too
#   --same         compare the two sides' stdout of their first runs;
#                  prints "outputs: same" or "outputs: DIFFER" (and the
#                  first lines of the diff), exits 3 on a difference
#   --same-filter CMD   the same, each stdout through the filter CMD
#                  first (one that drops the timing columns)
#   --keep DIR     keep every run's stdout and stderr in DIR
#   --no-make      use the working tree's build/metamorph as it is
# Exit: 0 done, 2 usage or build failure, 3 outputs differ (--same), or
# the exit code of a failing run (both sides are expected to succeed).
set -u
usage() {
    sed -n '2,/^# Exit/p' "$0" | sed 's/^# \{0,1\}//' >&2
    exit 2
}
runs=5 metric='' same=0 same_filter='' keep='' make_new=1
while [ $# -gt 0 ]; do
    case $1 in
    --runs) [ $# -ge 2 ] || usage; runs=$2; shift 2 ;;
    --metric) [ $# -ge 2 ] || usage; metric=$2; shift 2 ;;
    --same) same=1; shift ;;
    --same-filter) [ $# -ge 2 ] || usage; same=1; same_filter=$2; shift 2 ;;
    --keep) [ $# -ge 2 ] || usage; keep=$2; shift 2 ;;
    --no-make) make_new=0; shift ;;
    -h | --help) usage ;;
    --*) echo "ab.sh: unknown option $1 (see tools/ab.sh --help)" >&2; exit 2 ;;
    *) break ;;
    esac
done
if [ $# -lt 3 ] || [ "$2" != -- ]; then
    echo "ab.sh: expected REV -- COMMAND... (see tools/ab.sh --help)" >&2
    exit 2
fi
case $runs in
'' | *[!0-9]*) echo "ab.sh: --runs $runs: expected a whole number >= 5" >&2; exit 2 ;;
esac
if [ "$runs" -lt 5 ]; then
    echo "ab.sh: --runs $runs: expected a whole number >= 5" >&2
    exit 2
fi
rev=$1
shift 2
cmd=("$@")

top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top" || exit 2
sha=$(git rev-parse --verify --quiet "$rev^{commit}") || {
    echo "ab.sh: $rev: not a revision of $top" >&2
    exit 2
}
cache=${AB_CACHE:-${TMPDIR:-/tmp}/metamorph-ab}
old_dir=$cache/$sha
old_bin=$old_dir/build/metamorph
if [ ! -x "$old_bin" ]; then
    echo "ab.sh: building $rev (${sha:0:12}) in $old_dir" >&2
    rm -rf "$old_dir.tmp"
    mkdir -p "$old_dir.tmp" || exit 2
    if ! git archive "$sha" | tar -x -C "$old_dir.tmp"; then
        echo "ab.sh: git archive $rev failed" >&2
        exit 2
    fi
    if ! make -C "$old_dir.tmp" -j2 build GIT_REV="${sha:0:12}" >"$old_dir.tmp/ab-build.log" 2>&1; then
        echo "ab.sh: building $rev failed; see $old_dir.tmp/ab-build.log" >&2
        exit 2
    fi
    rm -rf "$old_dir"
    mv "$old_dir.tmp" "$old_dir" || exit 2
fi
new_bin=$top/build/metamorph
if [ "$make_new" = 1 ] && ! make -j2 build >/dev/null; then
    echo "ab.sh: building the working tree failed (make -j2 build)" >&2
    exit 2
fi
[ -x "$new_bin" ] || { echo "ab.sh: $new_bin: not built (make -j2 build)" >&2; exit 2; }

# the command line for one binary
has_placeholder=0
for w in "${cmd[@]}"; do
    case $w in *'{bin}'*) has_placeholder=1 ;; esac
done
if [ "$has_placeholder" = 0 ]; then
    case ${cmd[0]} in
    build/metamorph | ./build/metamorph | metamorph) cmd[0]='{bin}' ;;
    *)
        echo "ab.sh: the command has no {bin} and does not start with build/metamorph" >&2
        exit 2
        ;;
    esac
fi
line_for() {
    local bin=$1 w
    argv=()
    for w in "${cmd[@]}"; do
        argv+=("${w//\{bin\}/$bin}")
    done
}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
[ -n "$keep" ] && mkdir -p "$keep"

# run SIDE BIN I: one timed run; appends "wall cpu [metric]" to $work/SIDE
run_one() {
    local side=$1 bin=$2 i=$3 out err t0 t1 c0 c1 rc
    out=$work/$side.$i.out
    err=$work/$side.$i.err
    line_for "$bin"
    # CPU time of finished children, from bash's own counters (times)
    # (the builtin in this shell: in a $(...) subshell it would count
    # the subshell's children, none)
    times >"$work/times0"
    t0=$EPOCHREALTIME
    "${argv[@]}" >"$out" 2>"$err"
    rc=$?
    t1=$EPOCHREALTIME
    times >"$work/times1"
    c0=$(tail -1 "$work/times0")
    c1=$(tail -1 "$work/times1")
    if [ $rc -ne 0 ]; then
        echo "ab.sh: $side run $i exited $rc: ${argv[*]}" >&2
        tail -5 "$err" >&2
        exit $rc
    fi
    local m=''
    if [ -n "$metric" ]; then
        m=$(bash -c "$metric" <"$out" | head -1)
        case $m in
        '' | *[!0-9.eE+-]*)
            echo "ab.sh: --metric printed '$m' for $side run $i (expected one number)" >&2
            exit 2
            ;;
        esac
    fi
    python3 - "$t0" "$t1" "$c0" "$c1" "$m" >>"$work/$side" <<'EOF'
import sys
def secs(field):  # bash `times`: 0m1.234s
    m, s = field.rstrip('s').split('m')
    return 60 * float(m) + float(s)
t0, t1, c0, c1, m = sys.argv[1:]
cpu = sum(map(secs, c1.split())) - sum(map(secs, c0.split()))
print(f"{float(t1) - float(t0):.6f} {cpu:.6f} {m}".rstrip())
EOF
    if [ -n "$keep" ]; then
        cp "$out" "$keep/$side.$i.out"
        cp "$err" "$keep/$side.$i.err"
    fi
}

echo "ab: OLD = $rev (${sha:0:12}) $old_bin"
if [ "$make_new" = 1 ]; then
    echo "ab: NEW = working tree $(git rev-parse --short=12 HEAD)$(git diff --quiet HEAD -- 2>/dev/null || echo '+changes') $new_bin"
else # --no-make: the binary may be older than the tree
    echo "ab: NEW = $new_bin as it is (--no-make: not rebuilt, built $(date -u -r "$new_bin" +%Y-%m-%dT%H:%M:%SZ); the tree is at $(git rev-parse --short=12 HEAD)$(git diff --quiet HEAD -- 2>/dev/null || echo '+changes'))"
fi
line_for '{bin}'
echo "ab: command: ${argv[*]}   ($runs runs each, alternating OLD NEW)"
: >"$work/old"
: >"$work/new"
for ((i = 1; i <= runs; i++)); do
    run_one old "$old_bin" "$i"
    run_one new "$new_bin" "$i"
done

python3 - "$work/old" "$work/new" "$metric" <<'EOF'
import statistics, sys
old = [list(map(float, l.split())) for l in open(sys.argv[1])]
new = [list(map(float, l.split())) for l in open(sys.argv[2])]
names = ["wall s", "cpu s"] + (["metric"] if sys.argv[3] else [])
print(f"{'':8s} {'OLD min':>12s} {'OLD median':>12s} {'NEW min':>12s} {'NEW median':>12s} {'ratio min':>10s} {'ratio med':>10s}")
for k, name in enumerate(names):
    a = [r[k] for r in old]
    b = [r[k] for r in new]
    amin, amed, bmin, bmed = min(a), statistics.median(a), min(b), statistics.median(b)
    rmin = bmin / amin if amin > 0 else float('nan')
    rmed = bmed / amed if amed > 0 else float('nan')
    print(f"{name:8s} {amin:12.6g} {amed:12.6g} {bmin:12.6g} {bmed:12.6g} {rmin:10.3f} {rmed:10.3f}")
EOF

if [ "$same" = 1 ]; then
    a=$work/old.1.out b=$work/new.1.out
    if [ -n "$same_filter" ]; then
        bash -c "$same_filter" <"$a" >"$work/old.f" && bash -c "$same_filter" <"$b" >"$work/new.f"
        a=$work/old.f b=$work/new.f
    fi
    if cmp -s "$a" "$b"; then
        echo "outputs: same"
    else
        echo "outputs: DIFFER"
        diff "$a" "$b" | head -20
        exit 3
    fi
fi
exit 0
