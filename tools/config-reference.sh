#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Replaces the parameter reference of docs/config.md (between the params
# markers) with the output of `metamorph config --markdown`
# (`make config-reference`; tests/test_config.c fails while it is stale).
#   tools/config-reference.sh BUILD/metamorph [docs/config.md]
set -euo pipefail
bin=$1
doc=${2:-docs/config.md}
tmp=$(mktemp)
trap 'rm -f "$tmp" "$tmp.md"' EXIT
"$bin" config --markdown > "$tmp.md"
awk -v f="$tmp.md" '
  /<!-- BEGIN params -->/ { print; while ((getline l < f) > 0) print l; skip = 1; next }
  /<!-- END params -->/ { skip = 0 }
  !skip { print }' "$doc" > "$tmp"
cat "$tmp" > "$doc"
