#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_build.sh BUILD - building the way a cluster user does (docs/slurm.md,
# "Building on a cluster"): no root, no apt, dependencies where modules put
# them.
#   - tools/find-deps.sh in made-up environments: each dependency found in
#     its documented order (HDF5: pkg-config hdf5-serial, pkg-config hdf5,
#     h5cc -showconfig, HDF5_DIR; CGAL_DIR, GMP_DIR, INIH_DIR, BOOST_DIR;
#     cairo optional), and `make` stops with one line per missing one;
#   - a user created here (useradd) builds a copy of the tree it owns,
#     with PKG_CONFIG_PATH at a folder where HDF5 is only hdf5.pc (a copy
#     of Debian's hdf5-serial.pc; the system's .pc files without HDF5 in
#     PKG_CONFIG_LIBDIR) and apt/dpkg/sudo replaced by stand-ins that note
#     any call: the build succeeds, never calls them;
#   - that user's `make install PREFIX=DIR`, a tiny campaign submitted from
#     the installed copy to a local Slurm (slurm/local-cluster.sh) that
#     finds bin/metamorph, configs/ and tools/figures.py beside it and ends
#     byte-identical to a direct run, then `make uninstall`;
#   - a `make NO_RENDER=1` build: no cairo linked, `render` says so in one
#     line, `evolve` checkpoints byte-identical to BUILD's.
# The user and everything under the temporary folder are removed on every
# exit path (a watchdog does it if this script is killed). Without root:
# the build runs as the current user and the campaign is skipped, with a
# note. Needs no network.
set -u
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
source "$here/lib.sh"
source "$root/tools/mpi-env.sh"
[ -d "$build" ] || build=$root/$build
build=$(cd "$build" 2>/dev/null && pwd) || { echo "it_build: no build folder $1" >&2; exit 1; }
bin=$build/metamorph
# the makes below are ours, not the caller's (make test passes its settings)
unset MAKEFLAGS MFLAGS MAKELEVEL
export -n MAKEFLAGS 2>/dev/null

tmp=$(mktemp -d /tmp/mm-it-build.XXXXXX)
chmod 755 "$tmp"
user=""
cluster=$tmp/cluster
# Idempotent; reads its state from disk, so the watchdog can run it too.
cleanup() {
    if [ -f "$cluster/slurm.conf" ]; then
        [ -n "$user" ] && SLURM_CONF=$cluster/slurm.conf timeout 10 scancel --quiet -u "$user" 2>/dev/null
        bash "$root/slurm/local-cluster.sh" stop "$cluster" >/dev/null 2>&1
    fi
    if [ -n "$user" ] && id "$user" >/dev/null 2>&1; then
        local pids i
        for i in $(seq 1 40); do
            pids=$(pgrep -u "$user")
            [ -z "$pids" ] && break
            [ "$i" -gt 20 ] && kill -KILL $pids 2>/dev/null
            sleep 0.25
        done
        userdel "$user" 2>/dev/null || echo "it_build: warning: userdel $user failed"
    fi
    rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 1' INT TERM
if [ "$(id -u)" = 0 ]; then
    user=mmbuild$$
    me=$$
    ( trap '' INT TERM; while kill -0 "$me" 2>/dev/null; do sleep 2; done; cleanup ) </dev/null >/dev/null 2>&1 &
    disown $! 2>/dev/null
fi

# ---- made-up environments for tools/find-deps.sh ------------------------------
# A PATH folder with every /usr/bin command except the ones named.
shadow_path() { # DIR EXCLUDED...
    local d=$1 f
    shift
    mkdir -p "$d"
    cp -s /usr/bin/* "$d/" 2>/dev/null
    for f in "$@"; do rm -f "$d/$f"; done
}
shadow_path "$tmp/bin-noh5" h5cc h5pcc
shadow_path "$tmp/bin-nompi" h5cc h5pcc mpicc
# the system's .pc files without HDF5 (and variants without inih, cairo)
pc_dirs=$(pkg-config --variable pc_path pkg-config)
pc_copy() { # DIR EXCLUDED...: links to the system's .pc files, but the excluded
    local d=$1 p f
    shift
    mkdir -p "$d"
    for p in ${pc_dirs//:/ }; do
        [ -d "$p" ] && cp -sn "$p"/*.pc "$d/" 2>/dev/null
    done
    for f in "$@"; do rm -f "$d"/$f; done
}
pc_copy "$tmp/pc-sys" 'hdf5*.pc'
pc_copy "$tmp/pc-noinih" 'hdf5*.pc' inih.pc
pc_copy "$tmp/pc-nocairo" 'cairo*.pc'
mkdir -p "$tmp/pc-hdf5"
cp "$(pkg-config --variable pcfiledir hdf5-serial)/hdf5-serial.pc" "$tmp/pc-hdf5/hdf5.pc"
# install prefixes like a module's, made of links to Debian's files
h5inc=$(pkg-config --cflags-only-I hdf5-serial | sed 's/^-I//; s/ *$//')
h5lib=$(pkg-config --libs-only-L hdf5-serial | sed 's/^-L//; s/ *$//')
mkdir -p "$tmp/hdf5" "$tmp/inih/include" "$tmp/inih/lib" "$tmp/cgal/include" "$tmp/cgal/lib/cmake/CGAL" \
    "$tmp/gmp/include" "$tmp/gmp/lib"
ln -s "$h5inc" "$tmp/hdf5/include"
ln -s "$h5lib" "$tmp/hdf5/lib"
ln -s /usr/include/ini.h "$tmp/inih/include/ini.h"
ln -s "$(readlink -f "$(gcc -print-file-name=libinih.so)")" "$tmp/inih/lib/libinih.so"
ln -s /usr/include/CGAL "$tmp/cgal/include/CGAL"
: >"$tmp/cgal/lib/cmake/CGAL/CGALConfig.cmake"
ln -s "$(printf '#include <gmp.h>\n' | gcc -E -x c - | sed -n 's/^# [0-9]* "\(.*\/gmp.h\)".*/\1/p' | head -n1)" "$tmp/gmp/include/gmp.h"
ln -s "$(readlink -f "$(gcc -print-file-name=libgmp.so)")" "$tmp/gmp/lib/libgmp.so"

# deps OUT VAR=VALUE...: run find-deps.sh in a clean environment (PATH
# without h5cc and every .pc but HDF5's unless the caller says otherwise)
deps() {
    local o=$1
    shift
    env -i HOME="$tmp" PATH="$tmp/bin-noh5" PKG_CONFIG_LIBDIR="$tmp/pc-sys" "$@" \
        bash "$root/tools/find-deps.sh" >"$o" 2>"$o.err"
}
has() { # FILE LINE: the fragment has exactly this line
    grep -qxF -- "$2" "$1" || { echo "    expected '$2' in:"; sed 's/^/      /' "$1"; return 1; }
}
no_missing() { ! grep -q '^DEPS_MISSING' "$1" || { echo "    unexpected:"; grep '^DEPS_MISSING_' "$1"; return 1; }; }

debian_hdf5_serial_first() {
    deps "$tmp/d0" PATH=/usr/bin:/bin PKG_CONFIG_LIBDIR="$pc_dirs" && has "$tmp/d0" 'HDF5_FROM := pkg-config hdf5-serial' &&
        has "$tmp/d0" 'RENDER := 1' && no_missing "$tmp/d0" && [ ! -s "$tmp/d0.err" ]
}
hdf5_pc_only() {
    deps "$tmp/d1" PKG_CONFIG_PATH="$tmp/pc-hdf5" HDF5_DIR="$tmp/hdf5" &&
        has "$tmp/d1" 'HDF5_FROM := pkg-config hdf5' && has "$tmp/d1" "HDF5_CFLAGS := -I$h5inc" &&
        no_missing "$tmp/d1"
}
hdf5_h5cc_before_hdf5_dir() {
    deps "$tmp/d2" PATH=/usr/bin:/bin HDF5_DIR="$tmp/hdf5" &&
        grep -q '^HDF5_FROM := h5cc -showconfig (' "$tmp/d2" && has "$tmp/d2" "HDF5_CFLAGS := -I$h5inc" &&
        no_missing "$tmp/d2"
}
hdf5_dir_last_with_rpath() {
    deps "$tmp/d3" HDF5_DIR="$tmp/hdf5" && has "$tmp/d3" "HDF5_FROM := HDF5_DIR=$tmp/hdf5" &&
        has "$tmp/d3" "HDF5_LIBS := -L$tmp/hdf5/lib -lhdf5 -Wl,-rpath,$tmp/hdf5/lib" && no_missing "$tmp/d3"
}
# make itself: one line on stderr, exit 2, nothing compiled
make_says() { # PATTERN VAR=VALUE...
    local pat=$1
    shift
    env -i HOME="$tmp" PATH="$tmp/bin-noh5" PKG_CONFIG_LIBDIR="$tmp/pc-sys" "$@" \
        make -C "$root" BUILD="$tmp/b-refused" build >"$tmp/make.out" 2>"$tmp/make.err"
    local rc=$?
    if [ $rc != 2 ] || [ "$(wc -l <"$tmp/make.err")" != 1 ] || ! grep -qE -- "$pat" "$tmp/make.err"; then
        echo "    expected exit 2 and one line matching '$pat', got exit $rc:"
        sed 's/^/      /' "$tmp/make.err"
        return 1
    fi
    [ ! -d "$tmp/b-refused/obj" ] || { echo "    something was compiled"; return 1; }
}
hdf5_missing_one_line() {
    make_says '^Makefile:[0-9]+: \*\*\* HDF5 not found \(tried pkg-config hdf5-serial, pkg-config hdf5, h5cc -showconfig: no h5cc or h5pcc on PATH, HDF5_DIR: unset\): load the site.s HDF5 module, add its lib/pkgconfig to PKG_CONFIG_PATH, or set HDF5_DIR=PREFIX \(the folder with include/hdf5.h\)\.  Stop\.$'
}
hdf5_dir_wrong_says_which() {
    make_says 'HDF5 not found \(.*HDF5_DIR=/nonexistent: no /nonexistent/include/hdf5.h\)' HDF5_DIR=/nonexistent
}
mpicc_missing_one_line() {
    make_says "MPI: no mpicc on PATH: load the site's MPI \(module load openmpi, or any MPI-3 implementation\), or set CC=/path/to/mpicc" \
        PATH="$tmp/bin-nompi" PKG_CONFIG_PATH="$tmp/pc-hdf5"
}
cc_without_mpi_h() {
    make_says 'MPI: CC=gcc finds no <mpi.h>: set CC to the site.s MPI C compiler wrapper' CC=gcc \
        PKG_CONFIG_PATH="$tmp/pc-hdf5"
}
two_missing_two_lines() {
    env -i HOME="$tmp" PATH="$tmp/bin-noh5" PKG_CONFIG_LIBDIR="$tmp/pc-noinih" INIH_DIR=/nonexistent \
        make -C "$root" BUILD="$tmp/b-refused" build >"$tmp/make.out" 2>"$tmp/make.err"
    [ $? = 2 ] && [ "$(wc -l <"$tmp/make.err")" = 2 ] && grep -q '^HDF5 not found' "$tmp/make.err" &&
        grep -q 'libinih: INIH_DIR=/nonexistent: no /nonexistent/include/ini.h' "$tmp/make.err" ||
        { sed 's/^/      /' "$tmp/make.err"; return 1; }
}
inih_order() {
    deps "$tmp/i1" PKG_CONFIG_PATH="$tmp/pc-hdf5" INIH_DIR="$tmp/inih" && has "$tmp/i1" 'INIH_FROM := pkg-config inih' &&
        deps "$tmp/i2" PKG_CONFIG_LIBDIR="$tmp/pc-noinih" PKG_CONFIG_PATH="$tmp/pc-hdf5" INIH_DIR="$tmp/inih" &&
        has "$tmp/i2" "INIH_FROM := INIH_DIR=$tmp/inih" && no_missing "$tmp/i2" &&
        deps "$tmp/i3" PKG_CONFIG_LIBDIR="$tmp/pc-noinih" PKG_CONFIG_PATH="$tmp/pc-hdf5" &&
        has "$tmp/i3" "INIH_FROM := the compiler's path" && no_missing "$tmp/i3"
}
cgal_gmp_boost_dirs() {
    deps "$tmp/c1" PKG_CONFIG_PATH="$tmp/pc-hdf5" CGAL_DIR="$tmp/cgal" GMP_DIR="$tmp/gmp" &&
        has "$tmp/c1" "CGAL_CFLAGS := -I$tmp/cgal/include" && has "$tmp/c1" "GMP_FROM := GMP_DIR=$tmp/gmp" &&
        has "$tmp/c1" "GMP_LIBS := -L$tmp/gmp/lib -lgmp -Wl,-rpath,$tmp/gmp/lib" && no_missing "$tmp/c1" &&
        deps "$tmp/c2" PKG_CONFIG_PATH="$tmp/pc-hdf5" CGAL_DIR="$tmp/cgal/lib/cmake/CGAL" &&
        has "$tmp/c2" "CGAL_CFLAGS := -I$tmp/cgal/include" && no_missing "$tmp/c2" &&
        deps "$tmp/c3" PKG_CONFIG_PATH="$tmp/pc-hdf5" CGAL_DIR=/nonexistent BOOST_DIR=/nonexistent &&
        grep -qx 'DEPS_MISSING_CGAL := CGAL: CGAL_DIR=/nonexistent has no include/CGAL/: .*' "$tmp/c3" &&
        grep -qx 'DEPS_MISSING_BOOST := Boost: BOOST_DIR=/nonexistent has no include/boost/: .*' "$tmp/c3"
}
no_cairo_builds_without_pictures() {
    deps "$tmp/r1" PATH=/usr/bin:/bin PKG_CONFIG_LIBDIR="$tmp/pc-nocairo" && has "$tmp/r1" 'RENDER := 0' &&
        no_missing "$tmp/r1" && [ "$(wc -l <"$tmp/r1.err")" = 1 ] &&
        grep -q '^metamorph build: cairo not found (pkg-config cairo): building without pictures' "$tmp/r1.err" &&
        deps "$tmp/r2" PATH=/usr/bin:/bin PKG_CONFIG_LIBDIR="$pc_dirs" NO_RENDER=1 && has "$tmp/r2" 'RENDER := 0' &&
        [ ! -s "$tmp/r2.err" ] || { cat "$tmp/r1.err" "$tmp/r2.err"; return 1; }
}
it_check test_build_deps_debian_hdf5_serial_first debian_hdf5_serial_first
it_check test_build_deps_hdf5_pc_only hdf5_pc_only
it_check test_build_deps_hdf5_h5cc_before_hdf5_dir hdf5_h5cc_before_hdf5_dir
it_check test_build_deps_hdf5_dir_last_with_rpath hdf5_dir_last_with_rpath
it_check test_build_deps_hdf5_missing_one_line hdf5_missing_one_line
it_check test_build_deps_hdf5_dir_wrong_says_which hdf5_dir_wrong_says_which
it_check test_build_deps_mpicc_missing_one_line mpicc_missing_one_line
it_check test_build_deps_cc_without_mpi_h cc_without_mpi_h
it_check test_build_deps_two_missing_two_lines two_missing_two_lines
it_check test_build_deps_inih_order inih_order
it_check test_build_deps_cgal_gmp_boost_dirs cgal_gmp_boost_dirs
it_check test_build_deps_no_cairo_builds_without_pictures no_cairo_builds_without_pictures

# ---- an unprivileged user's build, install and campaign -----------------------
home=$tmp/home
mkdir -p "$home/noapt"
for c in apt apt-get dpkg dpkg-query sudo; do
    printf '#!/bin/sh\necho "%s $*" >>%s/apt-called\nexit 1\n' "$c" "$home" >"$home/noapt/$c"
    chmod 755 "$home/noapt/$c"
done
src=$home/src
prefix=$home/opt/metamorph
mkdir -p "$src"
if git -C "$root" rev-parse --git-dir >/dev/null 2>&1; then
    git -C "$root" ls-files -z -c -o --exclude-standard |
        tar -C "$root" --null --ignore-failed-read -T - -cf - 2>/dev/null | tar -C "$src" -xf -
else
    tar -C "$root" --exclude=./.git --exclude='./build*' --exclude=./runs -cf - . | tar -C "$src" -xf -
fi
if [ -n "$user" ]; then
    useradd --no-create-home --home-dir "$home" --shell /bin/bash "$user" ||
        { echo "it_build: useradd $user failed"; user=""; exit 1; }
    chown -R "$user:" "$home"
fi
as_user() { # COMMAND... as the user, with a cluster login's environment
    local e=(env -i HOME="$home" USER="${user:-$(id -un)}" LOGNAME="${user:-$(id -un)}" LANG=C
        PATH="$home/noapt:/usr/local/bin:/usr/bin:/bin" PKG_CONFIG_PATH="$tmp/pc-hdf5"
        PKG_CONFIG_LIBDIR="$tmp/pc-sys" "$@")
    if [ -n "$user" ]; then runuser -u "$user" -- "${e[@]}"; else "${e[@]}"; fi
}
[ -n "$user" ] || echo "it_build: NOTE: not root: the build runs as $(id -un), not as a user of its own"

user_build_with_hdf5_pc_only() {
    # the premise: this environment has HDF5 only as hdf5.pc
    if as_user pkg-config --exists hdf5-serial || ! as_user pkg-config --exists hdf5; then
        echo "    the test environment still has hdf5-serial.pc, or lacks hdf5.pc"
        return 1
    fi
    [ "$(id -u)" = 0 ] && [ "$(stat -c %U "$src/Makefile")" != "$user" ] && { echo "    $src is not the user's"; return 1; }
    local t0=$SECONDS
    as_user make -C "$src" -j2 build >"$tmp/user-build.log" 2>&1 || { tail -n 20 "$tmp/user-build.log"; return 1; }
    echo "    built in $((SECONDS - t0)) s as ${user:-$(id -un)}"
    as_user make -C "$src" show-deps >"$tmp/show-deps" 2>&1
    grep -q '^HDF5     pkg-config hdf5: ' "$tmp/show-deps" && grep -qx 'render   yes' "$tmp/show-deps" ||
        { cat "$tmp/show-deps"; return 1; }
    [ ! -e "$home/apt-called" ] || { echo "    apt was called:"; cat "$home/apt-called"; return 1; }
    as_user "$src/build/metamorph" --version >/dev/null
}
install_layout() {
    as_user make -C "$src" install PREFIX="$prefix" >"$tmp/install.log" 2>&1 || { cat "$tmp/install.log"; return 1; }
    ! grep -q '^  CC ' "$tmp/install.log" || { echo "    install compiled again"; return 1; }
    local f
    for f in bin/metamorph share/metamorph/slurm/submit share/metamorph/slurm/status \
        share/metamorph/slurm/campaign.sbatch share/metamorph/slurm/summary.sbatch \
        share/metamorph/slurm/local-cluster.sh share/metamorph/tools/figures.py \
        share/metamorph/tools/mpi-env.sh share/metamorph/tools/mpirun share/metamorph/tools/run-demo.sh; do
        [ -x "$prefix/$f" ] || { echo "    $prefix/$f missing or not executable"; return 1; }
    done
    for f in tiny demo paper-water2land paper-land2water; do
        [ -f "$prefix/share/metamorph/configs/$f.ini" ] || { echo "    configs/$f.ini missing"; return 1; }
    done
    as_user "$prefix/bin/metamorph" config "$prefix/share/metamorph/configs/tiny.ini" --hash >/dev/null
}
it_check test_build_user_build_with_hdf5_pc_only_no_apt user_build_with_hdf5_pc_only
it_check test_build_install_layout install_layout

# A 1-run campaign of tiny.ini from the installed copy: submit (no --bin)
# must find PREFIX/bin/metamorph, the summary PREFIX/share/metamorph/tools.
installed_campaign() {
    local share=$prefix/share/metamorph camp=$home/camp
    bash "$share/slurm/local-cluster.sh" start "$cluster" >"$tmp/cluster.log" 2>&1 ||
        { cat "$tmp/cluster.log"; return 1; }
    local sub=(env SLURM_CONF="$cluster/slurm.conf" bash -c 'source "$0/tools/mpi-env.sh"; exec "$0/slurm/submit" "$@"' "$share"
        --campaign "$camp" --scenarios water2land --config water2land="$share/configs/tiny.ini" --seeds 1
        --tasks-per-run 2 --time 00:10:00 --signal-margin 60 --setup "$share/tools/mpi-env.sh")
    as_user "${sub[@]}" >"$tmp/submit.out" 2>&1 || { cat "$tmp/submit.out"; return 1; }
    # the summary job is the last to finish: wait until the user has no job
    local t0=$SECONDS
    local q
    while ! q=$(SLURM_CONF=$cluster/slurm.conf timeout 10 squeue -h -u "$user" -o %i 2>/dev/null) || [ -n "$q" ]; do
        [ $((SECONDS - t0)) -lt 300 ] || { echo "    jobs still queued after 300 s: $q"; return 1; }
        sleep 1
    done
    echo "    campaign done $((SECONDS - t0)) s after submission"
    local run=$camp/water2land/seed-1
    [ -f "$run/COMPLETE" ] || { echo "    no COMPLETE"; tail -n 5 "$run/run.log" "$camp"/logs/* 2>/dev/null; return 1; }
    grep -qx "MM_BIN=$prefix/bin/metamorph" "$camp"/tasks/*.conf && grep -qx "MM_ROOT=$share" "$camp"/tasks/*.conf ||
        { echo "    the task settings do not point at the installed copy:"; cat "$camp"/tasks/*.conf; return 1; }
    [ -s "$camp/figures/fig6_fitness.png" ] || { echo "    no figures"; cat "$camp"/logs/summary-*.out; return 1; }
    as_user env SLURM_CONF="$cluster/slurm.conf" "$share/slurm/status" "$camp" >"$tmp/status.out" 2>&1
    grep -q '^water2land seed=1 complete ' "$tmp/status.out" || { echo "    status does not say complete:"; cat "$tmp/status.out"; return 1; }
    as_user bash -c 'source "$0"; exec mpirun -np 2 "$@"' "$share/tools/mpi-env.sh" "$prefix/bin/metamorph" evolve \
        "$share/configs/tiny.ini" --out "$home/direct" --seed 1 --quiet >"$tmp/direct.log" 2>&1 || { cat "$tmp/direct.log"; return 1; }
    cmp "$run/checkpoint.h5" "$home/direct/checkpoint.h5"
}
if [ -n "$user" ] && command -v slurmctld >/dev/null && command -v slurmd >/dev/null; then
    it_check test_build_installed_campaign_finds_its_siblings installed_campaign
    bash "$root/slurm/local-cluster.sh" stop "$cluster" >/dev/null 2>&1
else
    echo "it_build: NOTE: no campaign from the installed copy (needs root and slurmctld/slurmd)"
fi
uninstall_removes_it() {
    as_user make -C "$src" uninstall PREFIX="$prefix" >"$tmp/uninstall.log" 2>&1 || { cat "$tmp/uninstall.log"; return 1; }
    [ -z "$(find "$prefix" -type f)" ] && [ ! -e "$prefix/share/metamorph" ] ||
        { echo "    left behind:"; find "$prefix" | sed 's/^/      /'; return 1; }
}
it_check test_build_uninstall_removes_it uninstall_removes_it

# ---- make NO_RENDER=1 ------------------------------------------------------------
no_render_build() {
    # BUILD's revision and flags (optimisation, sanitizers), so only NO_RENDER differs
    local nr=$tmp/norender rev t0=$SECONDS flags=() stamp
    rev=$("$bin" --version | sed -n 's/.*(git \(.*\))$/\1/p')
    stamp=$(cat "$build/flags.stamp" 2>/dev/null)
    flags+=(OPT="$(grep -o -- ' -O[0-9sg]* ' <<<"$stamp" | head -n1 | tr -d ' ')")
    [[ $stamp != *-fsanitize=* ]] || flags+=(SAN=1)
    [[ $stamp != *-Werror* ]] || flags+=(WERROR=1)
    make -C "$root" -j2 NO_RENDER=1 BUILD="$nr" GIT_REV="$rev" "${flags[@]}" build >"$tmp/nr.log" 2>&1 ||
        { tail -n 20 "$tmp/nr.log"; return 1; }
    echo "    built in $((SECONDS - t0)) s"
    ! grep -q 'cairo' "$tmp/nr.log" || { echo "    the build talked of cairo:"; grep cairo "$tmp/nr.log"; return 1; }
    [ ! -e "$nr/lib/libmm_render.a" ] && ! ldd "$nr/metamorph" | grep -q libcairo ||
        { echo "    the render layer or cairo is still linked"; return 1; }
    it_expect_fail 1 '^metamorph: render: this build has no pictures \(built with NO_RENDER=1 or without cairo\); evolve, eval, inspect, export and config work as usual' \
        "$nr/metamorph" render --genome-file "$root/docs/render/genome-12.genome" --out "$tmp/nr-pics" || return 1
    [ ! -e "$tmp/nr-pics" ] || { echo "    render created its folder"; return 1; }
    local b
    for b in "$bin" "$nr/metamorph"; do
        rm -rf "$tmp/ev"
        mpirun -np 2 "$b" evolve "$root/configs/tiny.ini" --out "$tmp/ev" --quiet >"$tmp/ev.log" 2>&1 ||
            { cat "$tmp/ev.log"; return 1; }
        mv "$tmp/ev" "$tmp/ev-$([ "$b" = "$bin" ] && echo full || echo norender)"
    done
    local f
    for f in checkpoint.h5 checkpoint.prev.h5; do
        cmp "$tmp/ev-full/$f" "$tmp/ev-norender/$f" || return 1
    done
}
it_check test_build_no_render_says_so_same_checkpoints no_render_build
it_summary
