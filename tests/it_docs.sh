#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_docs.sh BUILD - the commands of README.md and docs/*.md run as written.
#
# Every fenced block tagged `sh run` (a shell block) or `python run` (run
# with /usr/bin/python3) is run, in the order of its file, in one scratch
# folder per file, and a block that fails fails the test with one line
# FILE:LINE naming its first command. Blocks tagged otherwise (`sh`:
# cluster jobs, paper-scale runs, benchmarks, placeholders) are not run;
# the test prints how many it skipped. A file with no block is fine.
#
# So that the whole test stays cheap, it substitutes, visibly, in the
# scratch folder (configs/, docs/, tools/, slurm/ are the repository's):
#   build/metamorph  a wrapper around BUILD/metamorph that gives `evolve`
#                    --set neat.population=12 neat.min_species=2
#                    neat.max_species=4, at most 2 generations (a larger
#                    --generations N or run.generations=N becomes 2) and
#                    checkpoint_every 1; `render` gets --frames 0 --no-video
#   tools/mpirun     the repository's, with at most 3 ranks (-n/-np)
# Everything else runs as a user would paste it.
set -u
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/.." && pwd)
build=${1:-build}
case "$build" in /*) ;; *) build=$top/$build ;; esac
# shellcheck source=SCRIPTDIR/lib.sh
source "$here/lib.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The wrappers the blocks see as build/metamorph and tools/mpirun.
make_wrappers() { # DIR
    local d=$1
    mkdir -p "$d/build" "$d/tools"
    cat >"$d/build/metamorph" <<EOF
#!/usr/bin/env bash
# it_docs.sh's stand-in: small evolve runs, renders without frames and videos.
real=$build/metamorph
EOF
    cat >>"$d/build/metamorph" <<'EOF'
cap() { [ "$1" -gt 2 ] 2>/dev/null && echo 2 || echo "$1"; }
case "${1:-}" in
evolve)
    shift
    args=()
    while [ $# -gt 0 ]; do
        case "$1" in
        --generations) args+=("$1" "$(cap "$2")"); shift 2 ;;
        --set)
            case "$2" in
            run.generations=*) args+=("$1" "run.generations=$(cap "${2#run.generations=}")") ;;
            *) args+=("$1" "$2") ;;
            esac
            shift 2 ;;
        *) args+=("$1"); shift ;;
        esac
    done
    exec "$real" evolve "${args[@]}" --set neat.population=12 --set neat.min_species=2 \
        --set neat.max_species=4 --set run.checkpoint_every=1 --set run.generations=2 ;;
render) shift; exec "$real" render --frames 0 --no-video "$@" ;;
*) exec "$real" "$@" ;;
esac
EOF
    # mpi_asan (tests/lib.sh): the MPI blocks run without ASan's leak
    # detection in the sanitized pass, as every MPI test does.
    cat >"$d/tools/mpirun" <<EOF
#!/usr/bin/env bash
# it_docs.sh's stand-in: the repository's tools/mpirun with at most 3 ranks.
${mpi_asan:+export ASAN_OPTIONS=$mpi_asan}
args=()
while [ \$# -gt 0 ]; do
    case "\$1" in
    -n | -np) args+=("\$1" "\$([ "\$2" -gt 3 ] && echo 3 || echo "\$2")"); shift 2 ;;
    *) args+=("\$1"); shift ;;
    esac
done
exec "$top/tools/mpirun" "\${args[@]}"
EOF
    chmod +x "$d/build/metamorph" "$d/tools/mpirun"
    local t
    for t in "$top"/tools/*; do
        [ "$(basename "$t")" = mpirun ] || ln -s "$t" "$d/tools/"
    done
    ln -s "$top/configs" "$top/docs" "$top/slurm" "$d/"
}

# run_blocks FILE: runs FILE's marked blocks; prints one line per failure.
ran=0
skipped=0
run_blocks() {
    local file=$1 rel=${1#"$top"/} d n=0 bad=0 line lang tag start body rc out
    d=$tmp/$(echo "$rel" | tr / _)
    mkdir -p "$d"
    make_wrappers "$d"
    local in=0 no=0
    while IFS= read -r line || [ -n "$line" ]; do
        no=$((no + 1))
        if [ $in = 0 ]; then
            case "$line" in
            '```'*)
                read -r lang tag <<<"${line#\`\`\`}"
                in=1
                start=$no
                body=
                ;;
            esac
            continue
        fi
        if [ "$line" != '```' ]; then
            body+="$line"$'\n'
            continue
        fi
        in=0
        if [ "$tag" != run ]; then
            case "$lang" in sh | bash | python) skipped=$((skipped + 1)) ;; esac
            continue
        fi
        n=$((n + 1))
        case "$lang" in
        sh | bash) out=$(cd "$d" && printf '%s' "$body" | timeout 300 bash -euo pipefail 2>&1) ;;
        python) out=$(cd "$d" && printf '%s' "$body" | timeout 120 /usr/bin/python3 - 2>&1) ;;
        *) out="unknown block language '$lang'"; false ;;
        esac
        rc=$?
        if [ $rc != 0 ]; then
            echo "    $rel:$start: block failed (exit $rc): $(printf '%s' "$body" | head -1)"
            printf '%s\n' "$out" | tail -8 | sed 's/^/      /'
            bad=1
        fi
    done <"$file"
    ran=$((ran + n))
    return $bad
}

docs_commands_run() {
    local f bad=0 t0=$SECONDS
    for f in "$top/README.md" "$top"/docs/*.md; do
        run_blocks "$f" || bad=1
    done
    echo "    ran $ran marked blocks, skipped $skipped blocks not marked run, in $((SECONDS - t0)) s"
    return $bad
}

# The runner itself: a failing block is reported with its file and line,
# and an unmarked one is not run.
failing_block_is_named() {
    local f=$tmp/self/doc.md out
    mkdir -p "$tmp/self"
    printf '# t\n\n```sh\nfalse\n```\n\ntext\n\n```sh run\ntrue\nexit 3\n```\n' >"$f"
    local ran0=$ran skipped0=$skipped
    out=$(run_blocks "$f")
    local rc=$?
    [ $rc != 0 ] || { echo "    a failing block passed"; return 1; }
    grep -q "doc.md:9: block failed (exit 3): true" <<<"$out" || { echo "    got: $out"; return 1; }
    ran=$ran0
    skipped=$skipped0
}

no_references_outside_the_repository() {
    local hits
    hits=$(cd "$top" && grep -rnIE 'NEAT-NOTES|HPC-NOTES|NUMERICS-NOTES|DESIGN\.md|STYLE\.md|/work/shared|\.\./shared' \
        --exclude-dir=.git --exclude-dir='build*' --exclude=it_docs.sh . 2>/dev/null)
    [ -z "$hits" ] || { echo "    developer notes users do not have:"; echo "$hits" | sed 's/^/      /'; return 1; }
}

it_check test_docs_failing_block_is_named failing_block_is_named
it_check test_docs_no_references_outside_the_repository no_references_outside_the_repository
it_check test_docs_commands_run docs_commands_run
it_summary
