#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_render.sh BUILD - `metamorph render` from the command line: pictures
# of the expected sizes from a genome file and from a real checkpoint (when
# evolve is built), the videos through the real ffmpeg (frames, size,
# duration exact), the checkpoint's d1/d2 reproduced, one-line refusals
# that leave nothing on disk.
set -u
build=${1:-build}
bin=$build/metamorph
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/.." && pwd)
# shellcheck source=lib.sh
source "$here/lib.sh"
tmp=$(mktemp -d /tmp/mm-it-render-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
genome=$top/docs/render/genome-12.genome

# A build without pictures (make NO_RENDER=1, or no cairo; its deps.mk
# says RENDER := 0): render must say so in one line and write nothing.
if grep -qx 'RENDER := 0' "$build/deps.mk" 2>/dev/null; then
    no_pictures_line() {
        it_expect_fail 1 '^metamorph: render: this build has no pictures' \
            "$bin" render --genome-file "$genome" --out "$tmp/none" && [ ! -e "$tmp/none" ]
    }
    echo "it_render: $build has no render layer (RENDER := 0): only its one line is tested"
    it_check test_render_cli_no_pictures_build_says_so no_pictures_line
    it_summary
    exit
fi

# width x height of a PNG from its IHDR chunk
png_size() { od -An -tu1 -j16 -N8 "$1" | awk '{printf "%dx%d\n", $1*16777216+$2*65536+$3*256+$4, $5*16777216+$6*65536+$7*256+$8}'; }

not_placeholder() {
    if "$bin" render --help 2>&1 | grep -q "not built yet"; then
        echo "    $bin render is the weak placeholder of app/main.c: the static link keeps it"
        echo "    and drops app/cmd_render.o (needs -Wl,--whole-archive or no weak fallbacks)"
        return 1
    fi
}

genome_file_pictures() {
    local out=$tmp/g12
    "$bin" render --genome-file "$genome" --out "$out" --panel 100 --frames 3 --no-video \
        >"$tmp/stdout" 2>"$tmp/stderr" || { cat "$tmp/stderr"; return 1; }
    # width x (labels + panels): under the panels a legend band of 40 px,
    # 18 px more per line its text needs beyond two at this width
    local f want got band
    for f in development.png:800x224 development.svg: larva_gait.png:600x124 larva_gait.svg: \
        adult_gait.png:600x124 adult_gait.svg: render.txt:; do
        want=${f#*:}
        f=${f%%:*}
        [ -s "$out/$f" ] || { echo "    $f missing or empty"; return 1; }
        grep -qx "$out/$f" "$tmp/stdout" || { echo "    $f not printed"; return 1; }
        [ -n "$want" ] || continue
        got=$(png_size "$out/$f")
        band=$((${got#*x} - ${want#*x}))
        if [ "${got%x*}" != "${want%x*}" ] || [ $band -lt 40 ] || [ $(((band - 40) % 18)) != 0 ]; then
            echo "    $f is $got, expected ${want%x*} x (${want#*x} + 40 + 18 k)"
            return 1
        fi
    done
    for f in larva adult; do
        local n
        n=$(ls "$out/frames/${f}_"*.png 2>/dev/null | wc -l)
        [ "$n" -ge 1 ] && [ "$n" -le 3 ] || { echo "    $n $f frames, expected 1..3"; return 1; }
        [ "$(png_size "$out/frames/${f}_0000.png")" = 200x150 ] || { echo "    frame size"; return 1; }
    done
    # the cells the evaluator counts for this genome (same config: the defaults)
    local cells
    cells=$("$bin" eval configs/tiny.ini --genome "$genome" 2>/dev/null | awk -F= '/^cells_larva=/ {print $2}')
    grep -q "^larva cells $cells body ok" "$out/render.txt" || { echo "    eval: $cells cells"; cat "$out/render.txt"; return 1; }
}

# The videos, through the real ffmpeg (a dependency: `make deps`), checked
# with ffprobe. Every frame is kept (--frames 100000: no stride), so a
# frame stands for T / (6 snapshots x 4) s of the run (render_life.c's
# recording, T the stage's period in render.txt) and an mp4 plays in real
# time: one frame every round(1000 T / 24) ms, its duration frames x that.
# gait.gif: per stage the last 30 frames taken every round(100 / ms)-th
# (10 fps, about real time), at half size, looping forever, the larva
# (water: light blue) before the adult (land: brown ground).
have_ffmpeg() {
    command -v ffmpeg >/dev/null && command -v ffprobe >/dev/null && return 0
    echo "    ffmpeg/ffprobe not installed: they are dependencies (make deps)"
    return 1
}
# "w,h,rate,duration,frames" of a video's first stream, frames counted by decoding
probe() {
    ffprobe -v error -count_frames -select_streams v:0 \
        -show_entries stream=width,height,r_frame_rate,duration,nb_read_frames -of csv=p=0 "$1"
}
# bottom-left pixel "r g b" of frame N of a video
corner_pixel() { # file n width height
    ffmpeg -nostdin -v error -i "$1" -vf "select=eq(n\\,$2)" -frames:v 1 -f rawvideo -pix_fmt rgb24 - |
        od -An -tu1 -j $((($4 - 1) * $3 * 3)) -N3 | awk '{print $1, $2, $3}'
}
videos_exact() {
    have_ffmpeg || return 1
    local out=$tmp/video
    "$bin" render --genome-file "$genome" --out "$out" --panel 40 --frames 100000 \
        >"$tmp/stdout" 2>"$tmp/stderr" || { cat "$tmp/stderr"; return 1; }
    [ ! -s "$tmp/stderr" ] || { echo "    stderr:"; cat "$tmp/stderr"; return 1; }
    local f n period ms want got gif_frames=0 step take
    for f in larva adult; do
        grep -qx "$out/$f.mp4" "$tmp/stdout" || { echo "    $f.mp4 not listed"; return 1; }
        n=$(ls "$out/frames/${f}_"*.png | wc -l)
        period=$(awk -v s=$f '$1 == s {for (i = 2; i < NF; i++) if ($i == "period") print $(i + 1)}' "$out/render.txt")
        ms=$(awk -v T="$period" 'BEGIN {printf "%d", 1000 * T / 24 + 0.5}')
        # 24 frames per motion cycle over the whole 11 s run (warm-up and evaluation)
        [ "$ms" -ge 10 ] && [ $(((n - 1) * ms)) -ge 10500 ] && [ $(((n - 1) * ms)) -le 11500 ] ||
            { echo "    $f: $n frames of $ms ms do not span the 11 s run"; return 1; }
        # ffprobe reduces the rate 1000/ms
        want="80,60,$(awk -v m="$ms" 'function g(a, b) {return b ? g(b, a % b) : a}
            BEGIN {d = g(1000, m); printf "%d/%d", 1000 / d, m / d}'),$(awk -v n="$n" -v m="$ms" 'BEGIN {printf "%.6f", n * m / 1000}'),$n"
        got=$(probe "$out/$f.mp4")
        [ "$got" = "$want" ] || { echo "    $f.mp4: w,h,rate,duration,frames $got, expected $want"; return 1; }
        grep -qx "video $f.mp4 frames $n interval_ms $ms size 80x60" "$out/render.txt" ||
            { echo "    render.txt:"; grep video "$out/render.txt"; return 1; }
        step=$(awk -v m="$ms" 'BEGIN {s = int(100 / m + 0.5); print s < 1 ? 1 : s}')
        take=$(((n + step - 1) / step))
        [ $take -gt 30 ] && take=30
        gif_frames=$((gif_frames + take))
    done
    grep -qx "$out/gait.gif" "$tmp/stdout" || { echo "    gait.gif not listed"; return 1; }
    want="40,30,10/1,$(awk -v n=$gif_frames 'BEGIN {printf "%.6f", n / 10}'),$gif_frames"
    got=$(probe "$out/gait.gif")
    [ "$got" = "$want" ] || { echo "    gait.gif: w,h,rate,duration,frames $got, expected $want"; return 1; }
    # loops forever: the NETSCAPE2.0 block with repeat count 0
    od -An -tx1 -v "$out/gait.gif" | tr -d ' \n' | grep -q '4e45545343415045322e300301000000' ||
        { echo "    gait.gif does not loop forever"; return 1; }
    local first last
    first=$(corner_pixel "$out/gait.gif" 0 40 30)
    last=$(corner_pixel "$out/gait.gif" $((gif_frames - 1)) 40 30)
    awk -v a="$first" -v b="$last" 'BEGIN {split(a, p); split(b, q); exit !(p[3] > p[1] + 20 && q[1] > q[3] + 20)}' ||
        { echo "    gait.gif: first frame's corner $first (expected water, blue), last $last (expected land, brown)"; return 1; }
    ! ls -d "$out"/.gait-gif-* "$out"/*.tmp >/dev/null 2>&1 || { echo "    temporary files left"; ls -a "$out"; return 1; }
}

# Without ffmpeg on PATH: the render succeeds, one line says there are no
# videos, and the pictures are byte for byte those of a render with the
# videos (the same input gives the same PNG, SVG and render.txt bytes;
# the videos' bytes are ffmpeg's business). An odd frame height (panel
# 50: 100x75) is padded to even in the mp4. --no-video: no videos, no line.
videos_without_ffmpeg() {
    have_ffmpeg || return 1
    local a=$tmp/with b=$tmp/without f n=0
    "$bin" render --genome-file "$genome" --out "$a" --panel 50 --frames 2 >/dev/null 2>"$tmp/stderr" ||
        { cat "$tmp/stderr"; return 1; }
    [ "$(probe "$a/larva.mp4" | cut -d, -f1,2,5)" = 100,76,2 ] ||
        { echo "    larva.mp4 of 2 100x75 frames: $(probe "$a/larva.mp4")"; return 1; }
    [ "$(probe "$a/gait.gif" | cut -d, -f1,2,5)" = 50,37,4 ] ||
        { echo "    gait.gif of 2 + 2 frames at half size: $(probe "$a/gait.gif")"; return 1; }
    PATH=/nonexistent "$bin" render --genome-file "$genome" --out "$b" --panel 50 --frames 2 \
        >"$tmp/stdout" 2>"$tmp/stderr" || { echo "    exit $?"; cat "$tmp/stderr"; return 1; }
    [ "$(wc -l <"$tmp/stderr")" = 1 ] && grep -q "ffmpeg is not on PATH: no larva.mp4, adult.mp4, gait.gif" "$tmp/stderr" ||
        { echo "    expected one line about ffmpeg, got:"; cat "$tmp/stderr"; return 1; }
    ! ls "$b"/*.mp4 "$b"/*.gif >/dev/null 2>&1 || { echo "    a video without ffmpeg?"; return 1; }
    ! grep -q '^video ' "$b/render.txt" || { echo "    render.txt lists videos"; return 1; }
    for f in $(cd "$a" && ls ./*.png ./*.svg frames/*.png); do
        cmp -s "$a/$f" "$b/$f" || { echo "    $f differs between two renders"; return 1; }
        n=$((n + 1))
    done
    [ $n = 10 ] || { echo "    $n pictures compared, expected 10"; return 1; }
    cmp -s <(grep -v '^video ' "$a/render.txt") "$b/render.txt" || { echo "    render.txt differs"; return 1; }
    "$bin" render --genome-file "$genome" --out "$tmp/novideo" --panel 50 --frames 2 --no-svg --no-video \
        >/dev/null 2>"$tmp/stderr" || return 1
    [ ! -s "$tmp/stderr" ] || { echo "    --no-video printed:"; cat "$tmp/stderr"; return 1; }
    ! ls "$tmp/novideo"/*.mp4 "$tmp/novideo"/*.gif >/dev/null 2>&1 || { echo "    a video despite --no-video"; return 1; }
}

refuses() { # name status pattern args...
    local want=$1 pattern=$2
    shift 2
    it_expect_fail "$want" "$pattern" "$bin" render "$@" || return 1
    [ ! -e "$tmp/none" ] || { echo "    $tmp/none was created by a refused command"; return 1; }
}
refuses_no_out() { refuses 2 "render: --out DIR is required" --genome-file "$genome"; }
refuses_two_inputs() { refuses 2 "either a CHECKPOINT or --genome-file" x.h5 --genome-file "$genome" --out "$tmp/none"; }
refuses_missing_genome() { refuses 1 "$tmp/nope.genome: cannot open" --genome-file "$tmp/nope.genome" --out "$tmp/none"; }
refuses_bad_times() { refuses 2 "metamorph: --times: step 500: expected increasing steps" --genome-file "$genome" --out "$tmp/none" --times 600,500; }
refuses_bad_genome_id() { refuses 2 "metamorph: --genome 7x: expected 'best' or a genome id" "$tmp/c.h5" --genome 7x --out "$tmp/none"; }
refuses_foreign_file() {
    printf 'not a checkpoint\n' >"$tmp/foreign.h5"
    refuses 1 "foreign.h5: no metamorph seal" "$tmp/foreign.h5" --out "$tmp/none"
}

# A real run: its champion's stored d1/d2 are reproduced by the render.
checkpoint_reproduces_scores() {
    if "$bin" evolve --help 2>&1 | grep -q "not built yet"; then
        echo "    metamorph evolve is not built: no checkpoint to render"
        return 1
    fi
    # the second run's scenario is a command-line override, not in its file
    local run sets
    for run in default land2water; do
        sets=()
        [ $run = land2water ] && sets=(--set eval.scenario=land2water)
        "$bin" evolve "$top/configs/tiny.ini" --out "$tmp/$run" --quiet "${sets[@]}" \
            >"$tmp/evolve.log" 2>&1 || { tail -5 "$tmp/evolve.log"; return 1; }
        "$bin" render "$tmp/$run/checkpoint.h5" --out "$tmp/$run/render" --frames 2 --no-video \
            >"$tmp/stdout" 2>"$tmp/stderr" || { cat "$tmp/stderr"; return 1; }
        [ -s "$tmp/$run/render/development.png" ] || { echo "    no development.png"; return 1; }
        ! grep -q "warning" "$tmp/stderr" || { echo "    $run:"; grep warning "$tmp/stderr"; return 1; }
        local line
        line=$(grep '^checkpoint /champion:' "$tmp/stdout") || { echo "    no score line"; cat "$tmp/stdout"; return 1; }
        # "checkpoint /champion: d1 A, d2 B; render: d1 A, d2 B" (printed %.17g:
        # the render's unrecorded runs are the evaluator's, bit for bit)
        awk '{ if ($4 != $9 || $6 != $11) exit 1 }' <<<"${line//[,;]/}" ||
            { echo "    $run: $line"; return 1; }
        grep -q "^scenario ${run/default/water2land}$" "$tmp/$run/render/render.txt" ||
            { echo "    $run: wrong scenario drawn"; return 1; }
    done
}

it_check test_render_cli_is_linked not_placeholder
it_check test_render_cli_genome_file_pictures genome_file_pictures
it_check test_render_cli_videos_exact videos_exact
it_check test_render_cli_videos_without_ffmpeg videos_without_ffmpeg
it_check test_render_cli_refuses_no_out refuses_no_out
it_check test_render_cli_refuses_two_inputs refuses_two_inputs
it_check test_render_cli_refuses_missing_genome refuses_missing_genome
it_check test_render_cli_refuses_bad_times refuses_bad_times
it_check test_render_cli_refuses_bad_genome_id refuses_bad_genome_id
it_check test_render_cli_refuses_foreign_file refuses_foreign_file
it_check test_render_cli_checkpoint_reproduces_scores checkpoint_reproduces_scores
it_summary
