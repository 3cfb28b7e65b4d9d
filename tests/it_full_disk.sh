#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_full_disk.sh BUILD - write errors during `metamorph evolve`
# (configs/tiny.ini): a resumed run on a small tmpfs with 20 kB left, whose
# next checkpoint does not fit (serial, and under mpirun with two
# workers), and a timings.csv row that cannot be written (a file-size
# limit, EFBIG). Each must exit 74, print one line naming the file and the
# error, leave no temporary file and the files already on disk as they
# were (the checkpoint written before the timings row is whole), and once
# there is room again --resume must end byte-identical to an uninterrupted
# run. Mounting the tmpfs needs root: without it those tests are SKIPPED
# (said so), not passed. Every run is under `timeout`.
set -u
build=${1:-build}
bin=$(cd "$(dirname "$build/metamorph")" && pwd)/metamorph
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=lib.sh
source "$here/lib.sh"
# shellcheck source=../tools/mpi-env.sh
source "$here/../tools/mpi-env.sh"
cfg=$here/../configs/tiny.ini
tmp=$(mktemp -d /tmp/mm-it-disk-XXXXXX)
mnt=$tmp/mnt
mounted=0
cleanup() {
    [ $mounted = 1 ] && umount "$mnt" 2>/dev/null
    rm -rf "$tmp"
}
trap cleanup EXIT
G=4 # the reference's generations; the interrupted runs stop at 2

evolve1() { timeout -k 5 120 "$bin" evolve "$cfg" --quiet "$@"; }
evolven() { ASAN_OPTIONS=$mpi_asan timeout -k 5 120 mpirun -n 3 "$bin" evolve "$cfg" --quiet "$@"; }

evolve1 --out "$tmp/ref" --generations $G >/dev/null 2>"$tmp/ref.err" &&
    evolve1 --out "$tmp/start" --generations 2 >/dev/null 2>"$tmp/start.err"
setup_rc=$?

# Every file of DIR with its checksum (what "as they were" means).
snapshot() { (cd "$1" && find . -type f | sort | xargs sha256sum); }
# The run's own error lines: stderr without info lines, warnings (the step
# guard's notes on the run's numerics) and mpirun's banner.
own_errors() { grep -a '^metamorph: ' "$1" | grep -avE '^metamorph: (info|warn): '; }

# rc, stderr file, file, error: exit 74 and exactly one line "FILE: cannot write: ERROR".
says_one_line() {
    local rc=$1 err=$2 file=$3 what=$4
    [ "$rc" = 74 ] || { echo "    exit $rc, expected 74:"; cat "$err"; return 1; }
    [ "$(own_errors "$err" | wc -l)" = 1 ] && own_errors "$err" | grep -qxF "metamorph: $file: cannot write: $what" ||
        { echo "    expected one line 'metamorph: $file: cannot write: $what', got:"; cat "$err"; return 1; }
}
no_temporary_files() {
    local left
    left=$(find "$1" -name '*.tmp*')
    [ -z "$left" ] || { echo "    left behind: $left"; return 1; }
}
# After a failure: --resume with room again ends as the uninterrupted run.
resumes_identical() { # DIR launcher
    local d=$1 launch=$2
    $launch --out "$d" --resume --generations $G >/dev/null 2>"$tmp/again.err" ||
        { echo "    the resume with room again failed:"; cat "$tmp/again.err"; return 1; }
    cmp "$tmp/ref/checkpoint.h5" "$d/checkpoint.h5" && cmp "$tmp/ref/checkpoint.prev.h5" "$d/checkpoint.prev.h5" ||
        { echo "    the resumed run differs from the uninterrupted one"; return 1; }
}

# A tmpfs for a copy of the 2-generation run and, once the filler is
# removed, the next checkpoint beside it (at least 300 kB); each test
# fills it to 20 kB left.
if [ "$(id -u)" = 0 ] && [ $setup_rc = 0 ] && mkdir -p "$mnt"; then
    need=$(($(du -sk "$tmp/start" | cut -f1) + $(du -sk "$tmp/ref/checkpoint.h5" | cut -f1) + 64))
    [ $need -lt 300 ] && need=300
    mount -t tmpfs -o size=${need}k tmpfs "$mnt" 2>"$tmp/mount.err" && mounted=1
fi
mount_why() {
    [ "$(id -u)" = 0 ] || { echo "mounting a tmpfs needs root (uid $(id -u))"; return; }
    echo "cannot mount a tmpfs here: $(head -1 "$tmp/mount.err" 2>/dev/null)"
}
fill_disk() {
    rm -rf "${mnt:?}"/*
    cp -a "$tmp/start" "$mnt/run" || return 1
    local avail
    avail=$(df -k --output=avail "$mnt" | tail -1)
    dd if=/dev/zero of="$mnt/fill" bs=1k count=$((avail - 20)) 2>/dev/null
    avail=$(df -k --output=avail "$mnt" | tail -1)
    [ "$avail" -le 24 ] || { echo "    $avail kB left, expected 20"; return 1; }
}

full_disk_checkpoint() { # launcher
    local launch=$1 d=$mnt/run
    fill_disk || return 1
    local before
    before=$(snapshot "$d")
    $launch --out "$d" --resume --generations $G >/dev/null 2>"$tmp/full.err"
    says_one_line $? "$tmp/full.err" "$d/checkpoint.h5.tmp" "No space left on device" || return 1
    no_temporary_files "$d" || return 1
    [ "$(snapshot "$d")" = "$before" ] || { echo "    files on disk changed:"; diff <(echo "$before") <(snapshot "$d"); return 1; }
    rm -f "$mnt/fill"
    resumes_identical "$d" "$launch"
}

# timings.csv longer than the checkpoints (padded with short rows) up to
# a few bytes below a file-size limit that the checkpoints stay under: the
# generation's checkpoint is written, its timings row only in part (a short
# write, then EFBIG: evolve ignores SIGXFSZ), and that part must be cut off
# again.
timings_write_error() {
    local d=$tmp/timings
    rm -rf "$d"
    cp -a "$tmp/start" "$d"
    local lim limit size row=0,0,12,0,0,0,0,0 # 17 bytes with its newline
    lim=$(($(stat -c %s "$tmp/ref/checkpoint.h5") / 1024 + 16)) # KiB, ulimit -f's unit
    limit=$((lim * 1024))
    size=$(stat -c %s "$d/timings.csv")
    while [ $((size + 1700 + 17)) -lt $limit ]; do
        for _ in $(seq 100); do echo "$row"; done >>"$d/timings.csv"
        size=$((size + 1700))
    done
    while [ $((size + 17)) -lt $limit ]; do
        echo "$row" >>"$d/timings.csv"
        size=$((size + 17))
    done
    [ "$(stat -c %s "$d/timings.csv")" = $size ] || { echo "    padding went wrong"; return 1; }
    cp "$d/timings.csv" "$tmp/timings.before"
    (
        ulimit -f $lim
        evolve1 --out "$d" --resume --generations $G >/dev/null 2>"$tmp/timings.err"
    )
    says_one_line $? "$tmp/timings.err" "$d/timings.csv" "File too large" || return 1
    no_temporary_files "$d" || return 1
    cmp -s "$tmp/timings.before" "$d/timings.csv" || { echo "    timings.csv changed (a partial row?)"; return 1; }
    # generation 3's checkpoint came before its row, whole
    cmp "$d/checkpoint.h5" "$tmp/ref/checkpoint.prev.h5" ||
        { echo "    the checkpoint before the failed row is not generation 3's"; return 1; }
    resumes_identical "$d" evolve1
}

setup() { [ $setup_rc = 0 ] || { cat "$tmp/ref.err" "$tmp/start.err"; return 1; }; }
it_check test_evolve_write_error_setup setup
if [ $mounted = 1 ]; then
    it_check test_evolve_full_disk_checkpoint full_disk_checkpoint evolve1
    it_check test_evolve_full_disk_checkpoint_mpirun full_disk_checkpoint evolven
else
    it_skip test_evolve_full_disk_checkpoint "$(mount_why)"
    it_skip test_evolve_full_disk_checkpoint_mpirun "$(mount_why)"
fi
it_check test_evolve_timings_write_error timings_write_error
it_summary
