#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# find-deps.sh - where this machine keeps metamorph's build dependencies
# (the Makefile runs it before a build; docs/slurm.md, "Building on a cluster").
# Needs bash, the compilers and optionally pkg-config; installs nothing.
#
#   tools/find-deps.sh               prints a makefile fragment on stdout
#   tools/find-deps.sh --cache FILE  writes it to FILE instead, and only
#       looks again when the settings below (or PATH, PKG_CONFIG_PATH,
#       ..., or this script) changed since FILE was written complete; a
#       FILE with something missing or no cairo is never reused
#
# Reads from the environment (the Makefile passes its variables): CC
# (mpicc), CXX (g++), PKG_CONFIG (pkg-config), NO_RENDER (1: no cairo, on
# purpose), HDF5_DIR, CGAL_DIR, BOOST_DIR, GMP_DIR, INIH_DIR (each an
# install prefix: the folder with include/ and lib/, lib64/ or
# lib/ARCH-linux-gnu/).
#
# Each dependency is looked for in this order; the first that has it wins:
#   MPI     the CC compiler wrapper (mpicc on PATH); its <mpi.h> must be
#           MPI-3 or later (any implementation)
#   HDF5    pkg-config hdf5-serial, pkg-config hdf5, h5cc (else h5pcc)
#           -showconfig (its installation point), HDF5_DIR
#   CGAL    CGAL_DIR, else the C++ compiler's own path (CGAL 5 or later,
#           header-only); Boost, whose headers CGAL's include: BOOST_DIR,
#           else the compiler's path
#   GMP     GMP_DIR, pkg-config gmp, the compiler's path
#   libinih pkg-config inih, INIH_DIR, the compiler's path
#   cairo   pkg-config cairo, unless NO_RENDER=1. Optional: without it the
#           build has no pictures (RENDER := 0) and one line on stderr says
#           so (none with NO_RENDER=1, which asks for it)
# Then one compile and link of a C program with all of them (and one
# preprocessor run for CGAL) proves it; only when that fails are they
# probed one by one to name the culprit. A library found outside /usr and
# /lib is linked with -Wl,-rpath, so the binary finds it at run time
# without LD_LIBRARY_PATH.
#
# The fragment sets NAME_FROM (how it was found), NAME_CFLAGS, NAME_LIBS,
# RENDER (1 or 0) and, for each dependency that is missing, DEPS_MISSING
# += NAME and DEPS_MISSING_NAME := one line saying what was tried and what
# to set. Exit status 0 (a missing dependency is reported in the
# fragment); 2 on a bad argument.
set -u
cache=""
case "$#:${1:-}" in
0:) ;;
2:--cache) cache=$2 ;;
*) echo "find-deps: usage: tools/find-deps.sh [--cache FILE] (settings come from the environment)" >&2; exit 2 ;;
esac

CC=${CC:-mpicc}
CXX=${CXX:-g++}
PKG_CONFIG=${PKG_CONFIG:-pkg-config}
key=$({
    for v in CC CXX PKG_CONFIG NO_RENDER HDF5_DIR CGAL_DIR BOOST_DIR GMP_DIR INIH_DIR PATH \
        PKG_CONFIG_PATH PKG_CONFIG_LIBDIR CPATH C_INCLUDE_PATH CPLUS_INCLUDE_PATH LIBRARY_PATH; do
        printf '%s=%s\n' "$v" "${!v:-}"
    done
    cat "$0"
} | cksum)
[ -n "$cache" ] && [ "$(head -n1 "$cache" 2>/dev/null)" = "# key $key" ] && exit 0
tmp=$(mktemp -d "${TMPDIR:-/tmp}/mm-find-deps.XXXXXX") || exit 2
trap 'rm -rf "$tmp"' EXIT

out=()
emit() { # NAME VALUE: one make assignment; $ and # escaped for make
    local v=${2%% }
    v=${v//\$/\$\$}
    v=${v//#/\\#}
    out+=("$1 := $v")
}
missing() { # NAME LINE
    out+=("DEPS_MISSING += $1")
    emit "DEPS_MISSING_$1" "$2"
}
joined() { local IFS=';'; echo "$*" | sed 's/;/, /g'; } # A B C -> "A, B, C"

has_pc() { command -v "$PKG_CONFIG" >/dev/null 2>&1 && "$PKG_CONFIG" --exists "$1" 2>/dev/null; }
tool_of() { set -- $1; echo "${1:-}"; } # first word: CC may be "ccache mpicc"
have_tool() { command -v "$(tool_of "$1")" >/dev/null 2>&1; }

libdir() { # PREFIX NAME -> PREFIX/lib64, PREFIX/lib or PREFIX/lib/ARCH-linux-gnu (meson on Debian), whichever has libNAME
    local d
    for d in "$1/lib64" "$1/lib" "$1"/lib/*-linux-gnu; do
        if compgen -G "$d/lib$2.so*" >/dev/null || [ -f "$d/lib$2.a" ]; then
            echo "$d"
            return 0
        fi
    done
    return 1
}
from_prefix() { # VAR PREFIX HEADER LIB: VAR_cflags/VAR_libs from PREFIX, or fail with $why
    local lib
    why=""
    [ -f "$2/include/$3" ] || { why="no $2/include/$3"; return 1; }
    lib=$(libdir "$2" "$4") || { why="no lib$4 in $2/lib or $2/lib64"; return 1; }
    printf -v "$1_cflags" '%s' "-I$2/include"
    printf -v "$1_libs" '%s' "-L$lib -l$4"
}
rpath() { # LIBS -> LIBS plus -Wl,-rpath,DIR for every -LDIR outside /usr and /lib
    local w extra=""
    for w in $1; do
        case "$w" in
        -L/usr | -L/usr/* | -L/lib | -L/lib/*) ;;
        -L*) extra+=" -Wl,-rpath,${w#-L}" ;;
        esac
    done
    echo "$1$extra"
}

# ---- MPI: the CC wrapper ----------------------------------------------------
mpi_ok=0
if ! have_tool "$CC"; then
    if [ "$(tool_of "$CC")" = mpicc ]; then
        missing MPI "MPI: no mpicc on PATH: load the site's MPI (module load openmpi, or any MPI-3 implementation), or set CC=/path/to/mpicc"
    else
        missing MPI "MPI: CC=$CC: no such command: set CC to the site's MPI C compiler wrapper (mpicc; on Cray: cc)"
    fi
elif ! pp=$(printf '#include <mpi.h>\nMM_MPI_VERSION MPI_VERSION\n' | $CC -E -P -x c - 2>/dev/null); then
    missing MPI "MPI: CC=$CC finds no <mpi.h>: set CC to the site's MPI C compiler wrapper (mpicc; on Cray: cc), or load the site's MPI module"
else
    v=$(sed -n 's/^MM_MPI_VERSION \([0-9]*\).*/\1/p' <<<"$pp" | tail -n1)
    if [ -z "$v" ] || [ "$v" -lt 3 ]; then
        missing MPI "MPI: the <mpi.h> of CC=$CC is MPI-${v:-?}; metamorph needs MPI-3 or later: load a newer MPI module"
    else
        mpi_ok=1
        emit MPI_FROM "$(command -v "$(tool_of "$CC")") (MPI-$v)"
    fi
fi
cxx_ok=1
if ! have_tool "$CXX"; then
    cxx_ok=0
    missing CXX "C++: CXX=$CXX: no such command (worker/delaunay.cpp uses CGAL: a C++17 compiler): set CXX, e.g. CXX=g++"
fi

# ---- where each library is (no compiler runs yet) ---------------------------
# NAME_from is empty when not found; NAME_tried lists what was looked at.
hdf5_from="" hdf5_cflags="" hdf5_libs="" hdf5_tried=()
static_extras() { # SETTINGS: a static-only HDF5 also needs the libraries it was built with
    local d=${hdf5_libs%% *}
    d=${d#-L}
    compgen -G "$d/libhdf5.so*" >/dev/null ||
        hdf5_libs+=" $(sed -n 's/^ *Extra libraries: *//p' "${1#-L}" 2>/dev/null | head -n1)"
}
for pc in hdf5-serial hdf5; do
    if has_pc $pc; then
        hdf5_from="pkg-config $pc"
        hdf5_cflags=$("$PKG_CONFIG" --cflags $pc) hdf5_libs=$("$PKG_CONFIG" --libs $pc)
        break
    fi
    hdf5_tried+=("pkg-config $pc")
done
if [ -z "$hdf5_from" ]; then
    h5=""
    for t in h5cc h5pcc; do command -v $t >/dev/null 2>&1 && { h5=$t; break; }; done
    if [ -z "$h5" ]; then
        hdf5_tried+=("h5cc -showconfig: no h5cc or h5pcc on PATH")
    else
        "$h5" -showconfig >"$tmp/h5.conf" 2>/dev/null
        p=$(sed -n 's/^ *Installation point: *//p' "$tmp/h5.conf" | head -n1)
        if [ -z "$p" ]; then
            hdf5_tried+=("$h5 -showconfig: no installation point")
        elif from_prefix hdf5 "$p" hdf5.h hdf5; then
            hdf5_from="$h5 -showconfig ($p)"
        else
            # Debian's flavoured layout (include/hdf5/serial) is not under
            # the installation point: take the -I and -L of `h5cc -show`.
            inc="" lib=""
            for w in $("$h5" -show 2>/dev/null); do
                case $w in
                -I*) [ -n "$inc" ] || inc=${w#-I} ;;
                -L*) [ -n "$lib" ] || lib=${w#-L} ;;
                esac
            done
            if [ -n "$inc" ] && [ -f "$inc/hdf5.h" ] && [ -n "$lib" ]; then
                hdf5_from="$h5 -showconfig ($p, with the -I/-L of $h5 -show)"
                hdf5_cflags="-I$inc" hdf5_libs="-L$lib -lhdf5"
            else
                hdf5_tried+=("$h5 -showconfig: $why")
            fi
        fi
        [ -z "$hdf5_from" ] || static_extras "$tmp/h5.conf"
    fi
fi
if [ -z "$hdf5_from" ]; then
    if [ -z "${HDF5_DIR:-}" ]; then
        hdf5_tried+=("HDF5_DIR: unset")
    elif from_prefix hdf5 "$HDF5_DIR" hdf5.h hdf5; then
        hdf5_from="HDF5_DIR=$HDF5_DIR"
        static_extras "${hdf5_libs%% *}/libhdf5.settings"
    else
        hdf5_tried+=("HDF5_DIR=$HDF5_DIR: $why")
    fi
fi
hdf5_hint="load the site's HDF5 module, add its lib/pkgconfig to PKG_CONFIG_PATH, or set HDF5_DIR=PREFIX (the folder with include/hdf5.h)"
[ -n "$hdf5_from" ] ||
    missing HDF5 "HDF5 not found (tried $(joined "${hdf5_tried[@]}")): $hdf5_hint"

# from_dir VAR DIRVAR HEADER LIB NAME: VAR from the prefix in $DIRVAR, or its missing line
from_dir() {
    local hint
    if from_prefix "$1" "${!2}" "$3" "$4"; then
        printf -v "$1_from" '%s' "$2=${!2}"
    else
        hint=$1_hint
        missing "${5^^}" "$5: $2=${!2}: $why: ${!hint}"
        printf -v "$1_from" '%s' -
    fi
}
from_pc() { # VAR PACKAGE
    printf -v "$1_from" '%s' "pkg-config $2"
    printf -v "$1_cflags" '%s' "$("$PKG_CONFIG" --cflags "$2")"
    printf -v "$1_libs" '%s' "$("$PKG_CONFIG" --libs "$2")"
}

gmp_from="" gmp_cflags="" gmp_libs="-lgmp"
gmp_hint="load the site's GMP module, or set GMP_DIR=PREFIX (the folder with include/gmp.h and lib/libgmp.so)"
if [ -n "${GMP_DIR:-}" ]; then
    from_dir gmp GMP_DIR gmp.h gmp GMP
elif has_pc gmp; then
    from_pc gmp gmp
fi
gmp_tried="GMP_DIR unset, no pkg-config gmp, no <gmp.h> for CC=$CC"

inih_from="" inih_cflags="" inih_libs="-linih"
inih_hint="build libinih (github.com/benhoyt/inih) into PREFIX and set INIH_DIR=PREFIX, or add its lib/pkgconfig to PKG_CONFIG_PATH"
if has_pc inih; then
    from_pc inih inih
elif [ -n "${INIH_DIR:-}" ]; then
    from_dir inih INIH_DIR ini.h inih libinih
fi
inih_tried="no pkg-config inih, INIH_DIR unset, no <ini.h> for CC=$CC"

render=0 cairo_from="" cairo_cflags="" cairo_libs=""
if [ "${NO_RENDER:-0}" = 1 ]; then
    cairo_from="not used (NO_RENDER=1)"
elif has_pc cairo; then
    render=1 cairo_from="pkg-config cairo"
    cairo_cflags=$("$PKG_CONFIG" --cflags cairo) cairo_libs=$("$PKG_CONFIG" --libs cairo)
else
    cairo_from="not found (pkg-config cairo): no pictures"
    echo "metamorph build: cairo not found (pkg-config cairo): building without pictures (\`metamorph render\` says so; everything else works); add cairo's lib/pkgconfig to PKG_CONFIG_PATH for pictures, or build with \`make NO_RENDER=1\` on purpose" >&2
fi

hdf5_libs=$(rpath "$hdf5_libs")
gmp_libs=$(rpath "$gmp_libs")
inih_libs=$(rpath "$inih_libs")
cairo_libs=$(rpath "$cairo_libs")

# ---- proof: one compile and link of everything C links ----------------------
c_probe() { # HEADERS... -> $tmp/probe.c
    local h
    for h in "$@"; do printf '#include <%s>\n' "$h"; done >"$tmp/probe.c"
    printf 'int main(void) { return 0; }\n' >>"$tmp/probe.c"
}
c_link() { # CFLAGS LIBS: 0 when $tmp/probe.c compiles and links
    $CC $1 "$tmp/probe.c" -o "$tmp/probe" $2 >"$tmp/err" 2>&1
}
system="the compiler's path"
first_error() { grep -m1 -E 'error|cannot find|undefined' "$tmp/err" || head -n1 "$tmp/err"; }
if [ $mpi_ok = 1 ] && [ -n "$hdf5_from" ]; then
    hdrs="hdf5.h ini.h" all_c="$hdf5_cflags $inih_cflags" all_l="$hdf5_libs $inih_libs"
    [ $render = 1 ] && hdrs+=" cairo.h" all_c+=" $cairo_cflags" all_l+=" $cairo_libs"
    c_probe $hdrs gmp.h
    if ! c_link "$all_c $gmp_cflags" "$all_l $gmp_libs"; then
        # one by one, to say which (header first, then library)
        for n in hdf5:hdf5.h:HDF5 inih:ini.h:INIH gmp:gmp.h:GMP cairo:cairo.h:CAIRO; do
            IFS=: read -r v h name <<<"$n"
            eval "from=\$${v}_from cf=\$${v}_cflags lb=\$${v}_libs"
            [ "$from" != - ] || continue
            [ $v != cairo ] || [ $render = 1 ] || continue
            c_probe "$h"
            if ! $CC -c $cf "$tmp/probe.c" -o "$tmp/probe.o" >"$tmp/err" 2>&1; then
                if [ -z "$from" ]; then
                    eval "tr=\$${v}_tried hint=\$${v}_hint"
                    missing "$name" "${name/INIH/libinih} not found ($tr): $hint"
                else
                    missing "$name" "${name/INIH/libinih} from $from: <$h> does not compile with '$cf': $(first_error)"
                fi
            elif ! c_link "$cf" "$lb"; then
                [ -n "$from" ] || from=$system
                missing "${name}_LINK" "${name/INIH/libinih} from $from: linking with '$lb' fails: $(first_error)"
            fi
        done
    fi
fi
[ -n "$gmp_from" ] || gmp_from=$system
[ -n "$inih_from" ] || inih_from=$system

# ---- CGAL and Boost: headers for the C++ compiler -----------------------------
cgal_from="the C++ compiler's path" cgal_cflags=""
cgal_hint="load the site's CGAL module, or set CGAL_DIR=PREFIX (the folder with include/CGAL/; CGAL 5 or later, header-only)"
if [ -n "${CGAL_DIR:-}" ]; then
    d=$CGAL_DIR
    # CMake's CGAL_DIR is PREFIX/lib/cmake/CGAL (CGALConfig.cmake's folder)
    [ -d "$d/include/CGAL" ] || [ ! -f "$d/CGALConfig.cmake" ] || d=$(cd "$d/../../.." && pwd)
    cgal_from="CGAL_DIR=$CGAL_DIR" cgal_cflags="-I$d/include"
    [ -d "$d/include/CGAL" ] || { missing CGAL "CGAL: CGAL_DIR=$CGAL_DIR has no include/CGAL/: $cgal_hint"; cxx_ok=0; }
fi
boost_from="the C++ compiler's path" boost_cflags=""
boost_hint="load the site's Boost module, or set BOOST_DIR=PREFIX (the folder with include/boost/; CGAL's headers include Boost's)"
if [ -n "${BOOST_DIR:-}" ]; then
    boost_from="BOOST_DIR=$BOOST_DIR" boost_cflags="-I$BOOST_DIR/include"
    [ -d "$BOOST_DIR/include/boost" ] || { missing BOOST "Boost: BOOST_DIR=$BOOST_DIR has no include/boost/: $boost_hint"; cxx_ok=0; }
fi
cxx_pp() { # HEADER [MACRO]: preprocess; prints "MM_VALUE <expansion>"
    printf '#include <%s>\nMM_VALUE %s\n' "$1" "${2:-0}" |
        $CXX -E -P -x c++ $cgal_cflags $boost_cflags - 2>/dev/null | sed -n 's/^MM_VALUE //p' | tail -n1
}
if [ $cxx_ok = 1 ]; then
    nr=$(cxx_pp CGAL/version.h CGAL_VERSION_NR)
    if [ -z "$nr" ]; then
        if [ -z "$(cxx_pp boost/config.hpp)" ]; then
            missing BOOST "Boost not found (${BOOST_DIR:+BOOST_DIR=$BOOST_DIR, }no <boost/config.hpp> for CXX=$CXX; CGAL's headers include it): $boost_hint"
        elif [ -z "${CGAL_DIR:-}" ]; then
            missing CGAL "CGAL not found (CGAL_DIR unset, no <CGAL/version.h> for CXX=$CXX): $cgal_hint"
        else
            missing CGAL "CGAL from $cgal_from: <CGAL/version.h> does not preprocess with '$cgal_cflags $boost_cflags': $cgal_hint"
        fi
    elif [ "${nr//[!0-9]/}" != "$nr" ] || [ "$nr" -lt 1050000000 ]; then
        missing CGAL "CGAL from $cgal_from is older than 5.0 (CGAL_VERSION_NR $nr); metamorph needs the header-only CGAL 5 or later: $cgal_hint"
    fi
fi

emit HDF5_FROM "$hdf5_from"
emit HDF5_CFLAGS "$hdf5_cflags"
emit HDF5_LIBS "$hdf5_libs"
emit CGAL_FROM "$cgal_from"
emit CGAL_CFLAGS "$cgal_cflags"
emit BOOST_FROM "$boost_from"
emit BOOST_CFLAGS "$boost_cflags"
emit GMP_FROM "$gmp_from"
emit GMP_CFLAGS "$gmp_cflags"
emit GMP_LIBS "$gmp_libs"
emit INIH_FROM "$inih_from"
emit INIH_CFLAGS "$inih_cflags"
emit INIH_LIBS "$inih_libs"
emit CAIRO_FROM "$cairo_from"
emit CAIRO_CFLAGS "$cairo_cflags"
emit CAIRO_LIBS "$cairo_libs"
emit RENDER "$render"
complete=1
[[ " ${out[*]} " != *" DEPS_MISSING += "* ]] || complete=0
[ $render = 1 ] || [ "${NO_RENDER:-0}" = 1 ] || complete=0
if [ -z "$cache" ]; then
    printf '%s\n' "# written by tools/find-deps.sh" "${out[@]}"
else
    { [ $complete = 1 ] && echo "# key $key" || echo "# key none: looked for again next time"
      echo "# written by tools/find-deps.sh (how each was found: make show-deps)"
      printf '%s\n' "${out[@]}"; } >"$cache.tmp" && mv -f "$cache.tmp" "$cache"
fi
