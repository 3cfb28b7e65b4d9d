#!/usr/bin/env bash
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

it_check test_cli_version_prints_revision version_prints_revision
it_check test_cli_help_lists_subcommands help_lists_subcommands
it_check test_cli_unknown_subcommand_exits_2 unknown_subcommand_exits_2
it_check test_cli_dump_prints_every_key dump_prints_every_key
it_check test_cli_unknown_key_names_file_line_key unknown_key_names_file_line_key
it_check test_cli_bad_value_names_expected bad_value_names_expected
it_check test_cli_missing_config_is_one_line missing_config_is_one_line
it_check test_cli_set_override_applies_and_checks set_override_applies_and_checks
it_check test_cli_hash_ignores_stop_generation hash_ignores_stop_generation
it_summary
