# SPDX-License-Identifier: GPL-3.0-or-later
# tests/lib.sh - helpers for integration scripts (tests/it_*.sh).
# Source it, call `it_check NAME COMMAND...` (passes when the command
# exits 0) for each test, or `it_skip NAME REASON` for one that cannot run
# here, then `it_summary` last: it prints cmocka-style summary lines,
# which tests/run.sh sums, and returns nonzero on failure.
IT_PASSED=0
# ASAN_OPTIONS for runs under mpirun: Open MPI's own allocations look like
# leaks to ASan, so in the sanitized pass (MM_SANITIZED) MPI runs go without
# leak detection; our leaks are caught by the serial runs and the unit tests.
mpi_asan=${ASAN_OPTIONS:-}
[ -n "${MM_SANITIZED:-}" ] && mpi_asan=detect_leaks=0:abort_on_error=0
IT_FAILED=()
IT_SKIPPED=0

it_check() {
    local name=$1
    shift
    echo "[ RUN      ] $name"
    if "$@"; then
        echo "[       OK ] $name"
        IT_PASSED=$((IT_PASSED + 1))
    else
        echo "[  FAILED  ] $name"
        IT_FAILED+=("$name")
    fi
}

# A test that cannot run on this machine: neither passed nor failed.
it_skip() { # NAME REASON
    echo "[ SKIPPED  ] $1: $2"
    IT_SKIPPED=$((IT_SKIPPED + 1))
}

it_summary() {
    echo "[==========] $((IT_PASSED + ${#IT_FAILED[@]})) test(s) run."
    echo "[  PASSED  ] $IT_PASSED test(s)."
    [ $IT_SKIPPED = 0 ] || echo "[  SKIPPED ] $IT_SKIPPED test(s)."
    if [ ${#IT_FAILED[@]} -gt 0 ]; then
        echo "[  FAILED  ] ${#IT_FAILED[@]} test(s), listed below:"
        printf '[  FAILED  ] %s\n' "${IT_FAILED[@]}"
        return 1
    fi
    return 0
}

# Expects COMMAND to exit with STATUS and print exactly one line on stderr
# matching the extended regex PATTERN:  it_expect_fail STATUS PATTERN CMD...
it_expect_fail() {
    local want=$1 pattern=$2
    shift 2
    local err rc
    err=$("$@" 2>&1 >/dev/null)
    rc=$?
    if [ "$rc" != "$want" ]; then
        echo "    expected exit $want, got $rc: $err"
        return 1
    fi
    if [ "$(printf '%s\n' "$err" | wc -l)" != 1 ] || ! printf '%s' "$err" | grep -qE "$pattern"; then
        echo "    expected one line matching '$pattern', got: $err"
        return 1
    fi
}
