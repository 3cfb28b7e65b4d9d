#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# check-spdx.sh [DIR] - every source file of the tree at DIR (default: the
# repository) names its license in its first three lines:
#   SPDX-License-Identifier: GPL-3.0-or-later
# Source files: *.c *.cpp *.h *.inl *.sh *.py *.sbatch, Makefile, and every
# other file whose first line is a shebang (slurm/submit, slurm/status,
# .ci/run). Prints one line per file without it ("FILE: no SPDX-License-
# Identifier: GPL-3.0-or-later in its first 3 lines") and exits 1; silent
# and 0 when every file has it. Build folders (build*/) and .git are not
# looked at.
set -u
top=${1:-$(cd "$(dirname "$0")/.." && pwd)}
want='SPDX-License-Identifier: GPL-3.0-or-later'
bad=0
while IFS= read -r -d '' f; do
    rel=${f#"$top"/}
    case "$rel" in
    *.c | *.cpp | *.h | *.inl | *.sh | *.py | *.sbatch | Makefile) ;;
    *) head -c 2 "$f" 2>/dev/null | grep -q '^#!' || continue ;;
    esac
    if ! head -n 3 "$f" | grep -qF "$want"; then
        echo "$rel: no $want in its first 3 lines"
        bad=1
    fi
done < <(find "$top" -type d \( -name .git -o -name 'build*' \) -prune -o -type f -print0 | sort -z)
exit $bad
