#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Replaces the README's parameter reference (between the params markers)
# with the output of `metamorph config --markdown`.
#   tools/readme-params.sh BUILD/metamorph [README.md]
set -euo pipefail
bin=$1
readme=${2:-README.md}
tmp=$(mktemp)
trap 'rm -f "$tmp" "$tmp.md"' EXIT
"$bin" config --markdown > "$tmp.md"
awk -v f="$tmp.md" '
  /<!-- BEGIN params -->/ { print; while ((getline l < f) > 0) print l; skip = 1; next }
  /<!-- END params -->/ { skip = 0 }
  !skip { print }' "$readme" > "$tmp"
cat "$tmp" > "$readme"
