#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_spdx.sh [BUILD] - tools/check-spdx.sh: every source file of the
# repository carries its SPDX license line, and a file planted in a copy of
# the tree without it (a C file, a shell script without an extension, a
# Python file with the line too far down) is reported as one line naming it.
# (BUILD is not used: the check reads sources only.)
set -u
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/.." && pwd)
# shellcheck source=SCRIPTDIR/lib.sh
source "$here/lib.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
check=$top/tools/check-spdx.sh

repository_has_spdx_everywhere() {
    local out
    out=$(bash "$check" "$top" 2>&1) || { echo "$out"; return 1; }
    [ -z "$out" ] || { echo "    exit 0 but printed: $out"; return 1; }
}

# expect_refused FILE CONTENT: a copy of the sources plus FILE holding
# CONTENT; the check must exit 1 with exactly one line naming FILE.
expect_refused() {
    local file=$1 content=$2 out rc
    rm -rf "$tmp/src"
    mkdir -p "$tmp/src"
    (cd "$top" && cp -r common worker master slurm tools "$tmp/src/")
    mkdir -p "$(dirname "$tmp/src/$file")"
    printf '%b' "$content" >"$tmp/src/$file"
    out=$(bash "$check" "$tmp/src" 2>&1)
    rc=$?
    if [ $rc != 1 ] || [ "$(printf '%s\n' "$out" | wc -l)" != 1 ] || ! grep -q "^$file: " <<<"$out"; then
        echo "    $file: exit $rc, expected 1 and one line naming it; got: $out"
        return 1
    fi
}

c_file_without_the_line_is_refused() { expect_refused common/new_module.c '#include "new_module.h"\n'; }
script_without_extension_is_refused() { expect_refused slurm/newscript '#!/usr/bin/env bash\necho hi\n'; }
line_below_the_third_is_refused() {
    expect_refused tools/new.py '#!/usr/bin/python3\n"""doc."""\nimport sys\n# SPDX-License-Identifier: GPL-3.0-or-later\n'
}
build_folders_are_not_sources() {
    local out
    rm -rf "$tmp/src"
    mkdir -p "$tmp/src/build/obj" "$tmp/src/build-asan"
    printf 'int x;\n' >"$tmp/src/build/obj/gen.c"
    printf 'int y;\n' >"$tmp/src/build-asan/gen.c"
    out=$(bash "$check" "$tmp/src" 2>&1) || { echo "    refused build folders: $out"; return 1; }
}

it_check repository_has_spdx_everywhere repository_has_spdx_everywhere
it_check c_file_without_the_line_is_refused c_file_without_the_line_is_refused
it_check script_without_extension_is_refused script_without_extension_is_refused
it_check line_below_the_third_is_refused line_below_the_third_is_refused
it_check build_folders_are_not_sources build_folders_are_not_sources
it_summary
