#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_cli.sh BUILD - the entry point and config from the command line.
set -u
build=${1:-build}
bin=$build/metamorph
here=$(cd "$(dirname "$0")" && pwd)
source "$here/lib.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

version_prints_revision() { "$bin" --version | grep -qE '^metamorph [0-9]+\.[0-9]+\.[0-9]+ \(git ([0-9a-f]+|unknown)\)$'; }
help_lists_subcommands() {
    local out
    out=$("$bin" help) || return 1
    for c in evolve eval render inspect config "bench physics" "bench xor"; do
        grep -q "metamorph $c" <<<"$out" || { echo "    help lacks $c"; return 1; }
    done
}
unknown_subcommand_exits_2() { it_expect_fail 2 "unknown subcommand 'frobnicate'" "$bin" frobnicate; }
dump_prints_every_key() {
    local n_keys n_dump
    n_keys=$("$bin" config --markdown | grep -c '^| `')
    n_dump=$("$bin" config configs/paper-water2land.ini --dump | grep -cE '^[a-z0-9_]+ = ')
    [ "$n_keys" -gt 0 ] && [ "$n_keys" = "$n_dump" ] || { echo "    $n_keys keys, $n_dump dumped"; return 1; }
}
unknown_key_names_file_line_key() {
    printf '[run]\nseed = 2\n\n[run]\ngeneratoins = 4\n' > "$tmp/bad.ini"
    it_expect_fail 2 "^$tmp/bad.ini:5: \[run\] generatoins: unknown key \(did you mean generations\?\)$" \
        "$bin" config "$tmp/bad.ini" --dump
}
bad_value_names_expected() {
    printf '[run]\ngenerations = many\n' > "$tmp/bad2.ini"
    it_expect_fail 2 "bad2.ini:2: \[run\] generations: expected an integer, found 'many'" \
        "$bin" config "$tmp/bad2.ini" --dump
}
missing_config_is_one_line() { it_expect_fail 1 "cannot open config" "$bin" config "$tmp/none.ini" --dump; }
set_override_applies_and_checks() {
    "$bin" config --set run.seed=42 --dump | grep -q '^seed = 42 ' || return 1
    it_expect_fail 2 "^--set run.sed=1: \[run\] sed: unknown key \(did you mean seed\?\)$" "$bin" config --set run.sed=1
}
hash_ignores_stop_generation() {
    local a b c
    a=$("$bin" config configs/tiny.ini --hash)
    b=$("$bin" config configs/tiny.ini --hash --set run.generations=77 --set run.checkpoint_every=3)
    c=$("$bin" config configs/tiny.ini --hash --set run.seed=99)
    [ "$a" = "$b" ] && [ "$a" != "$c" ]
}
# Every subcommand and benchmark reads its flags through one parser
# (common/args.h): a bad number is one line naming the command, the flag,
# the value and what was expected; nothing runs.
bad_numbers_name_the_flag() {
    local pat cmd
    while IFS='|' read -r pat cmd; do
        # shellcheck disable=SC2086
        it_expect_fail 2 "^metamorph: $pat$" "$bin" $cmd || { echo "    $cmd"; return 1; }
    done <<'EOF'
bench physics: --repeats 3x: expected an integer in 1\.\.64|bench physics --repeats 3x
bench develop: --reps 0: expected an integer in 1\.\.1000|bench develop --reps 0
bench eval: --genomes x: expected an integer in 1\.\.100000000|bench eval --genomes x
bench xor: --runs -1: expected an integer in 1\.\.100000000|bench xor --runs -1
bench workprecision: --side 99: expected an integer in 3\.\.16|bench workprecision --side 99
bench farm: --workers 4,x: expected comma-separated integers in 1\.\.256 \(at most 8\)|bench farm --workers 4,x
bench scaling: --scene air: expected water.land|bench scaling --scene air
bench convergence: --nudge 2: expected a length in \(0, 1\] L|bench convergence x.h5 --nudge 2
evolve: --generations 0: expected an integer in 1\.\.10000000|evolve configs/tiny.ini --out /nonexistent/x --generations 0
eval: --generation -1: expected an integer in 0\.\.2147483647|eval configs/tiny.ini --random 1 --generation -1
export: --out needs a value \(a file name\)|export x.h5 --out
config: unknown argument '--frob' \(usage: metamorph config .*\)|config --frob
inspect: unexpected argument b \(usage: metamorph inspect FILE.h5\)|inspect a b
EOF
}

it_check test_cli_version_prints_revision version_prints_revision
it_check test_cli_help_lists_subcommands help_lists_subcommands
it_check test_cli_unknown_subcommand_exits_2 unknown_subcommand_exits_2
it_check test_cli_dump_prints_every_key dump_prints_every_key
it_check test_cli_unknown_key_names_file_line_key unknown_key_names_file_line_key
it_check test_cli_bad_value_names_expected bad_value_names_expected
it_check test_cli_missing_config_is_one_line missing_config_is_one_line
it_check test_cli_set_override_applies_and_checks set_override_applies_and_checks
it_check test_cli_hash_ignores_stop_generation hash_ignores_stop_generation
it_check test_cli_bad_numbers_name_the_flag bad_numbers_name_the_flag
it_summary
