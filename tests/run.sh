#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs every test of the suite against one build folder:
#   tests/run.sh BUILD_DIR
# 1. each cmocka program BUILD_DIR/tests/test_* (under timeout);
# 2. each integration script tests/it_*.sh (MPI, CLI, files; under timeout),
#    which gets BUILD_DIR as $1 and prints cmocka-style summary lines.
# cmocka prints its summary on stderr, so everything is captured 2>&1.
# Ends with one line "suite: N passed, N failed" summed over cmocka's
# summaries (", N skipped" when a test could not run here: not a pass),
# and exits nonzero if anything failed.
set -u
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=../tools/mpi-env.sh
source "$here/../tools/mpi-env.sh"
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
# Open MPI's own allocations are reported as leaks; leaks of our code are
# caught by the unit tests, which run without MPI.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export MM_BUILD=$build

passed=0
failed=0
skipped=0
bad_programs=()
log=$(mktemp)
trap 'rm -f "$log"' EXIT

count() {
    local p f
    p=$(grep -aE '^\[  PASSED  \] [0-9]+ test' "$log" | awk '{s+=$4} END {print s+0}')
    f=$(grep -aE '^\[  FAILED  \] [0-9]+ test' "$log" | awk '{s+=$4} END {print s+0}')
    passed=$((passed + p))
    failed=$((failed + f))
    skipped=$((skipped + $(grep -aE '^\[  SKIPPED \] [0-9]+ test' "$log" | awk '{s+=$4} END {print s+0}')))
}

run_one() { # name, timeout, command...
    local name=$1 limit=$2
    shift 2
    local t0=$SECONDS
    timeout --kill-after=10 "$limit" "$@" >"$log" 2>&1
    local rc=$?
    cat "$log"
    count
    if [ $rc -ne 0 ]; then
        bad_programs+=("$name (exit $rc)")
        # a crash or timeout leaves no FAILED line: count it as a failure
        grep -qaE '^\[  FAILED  \]' "$log" || failed=$((failed + 1))
    fi
    echo "--- $name: exit $rc in $((SECONDS - t0)) s"
}

for t in "$build"/tests/test_*; do
    [ -x "$t" ] || continue
    run_one "$(basename "$t")" 600 "$t"
done
for s in "$here"/it_*.sh; do
    [ -f "$s" ] || continue
    case "$(basename "$s")" in
    it_slurm.sh) [ -n "${MM_SANITIZED:-}" ] && continue ;; # real daemons: once is enough
    it_build.sh) [ -n "${MM_SANITIZED:-}" ] && continue ;; # builds of their own: once is enough
    it_baselines.sh) [ -n "${MM_SANITIZED:-}" ] && continue ;; # 16 whole study runs: once is enough (their C paths run sanitized in test_evaluate, it_select)
    esac
    run_one "$(basename "$s")" 900 bash "$s" "$build"
done

echo
if [ ${#bad_programs[@]} -gt 0 ]; then
    echo "failing programs:"
    printf '  %s\n' "${bad_programs[@]}"
fi
skip_note=
[ $skipped -gt 0 ] && skip_note=", $skipped skipped"
echo "suite: $passed passed, $failed failed$skip_note"
[ $failed -eq 0 ] && [ ${#bad_programs[@]} -eq 0 ]
