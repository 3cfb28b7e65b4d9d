#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# it_plots.sh BUILD - the benchmark plots (bench workprecision --png runs
# tools/plot_workprecision.py, bench scaling --png tools/plot_scaling.py)
# from the committed CSVs: PNGs written, and the work-precision marker
# labels placed so that no two overlap (they used to pile up in clusters).
set -u
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/.." && pwd)
# shellcheck source=lib.sh
source "$here/lib.sh"
PY=/usr/bin/python3
tmp=$(mktemp -d /tmp/mm-it-plots-XXXXXX)
trap 'rm -rf "$tmp"' EXIT

is_png() { [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ]; }

plots_write_pngs() {
    $PY "$top/tools/plot_workprecision.py" "$top/docs/workprecision.csv" "$tmp/wp.png" || return 1
    $PY "$top/tools/plot_scaling.py" "$top/docs/scaling/after.csv" "$tmp/sc.png" || return 1
    is_png "$tmp/wp.png" && is_png "$tmp/sc.png" || { echo "    not PNGs"; return 1; }
}

labels_do_not_overlap() {
    PYTHONPATH=$top/tools $PY - "$top" "$tmp" <<'PYEOF'
import sys
sys.dont_write_bytecode = True
import plot_workprecision as W
top, tmp = sys.argv[1], sys.argv[2]
bad = []
for csv in ("workprecision.csv", "workprecision-uphill-shore.csv"):
    sys.argv = ["plot_workprecision.py", f"{top}/docs/{csv}", f"{tmp}/l.png"]
    W.main()
    if len(W.Labels.made) != 2:
        bad.append(f"{csv}: {len(W.Labels.made)} panels")
    for k, lab in enumerate(W.Labels.made):
        p = lab.placed
        if len(p) < 10:
            bad.append(f"{csv} panel {k}: only {len(p)} labels")
        for i in range(len(p)):
            for j in range(i):
                a, b = p[i], p[j]
                if not (a[2] < b[0] or b[2] < a[0] or a[3] < b[1] or b[3] < a[1]):
                    bad.append(f"{csv} panel {k}: labels {j} and {i} overlap")
print("\n".join("    " + x for x in bad))
sys.exit(1 if bad else 0)
PYEOF
}

it_check plots_bench_pngs_are_written plots_write_pngs
it_check plots_workprecision_marker_labels_do_not_overlap labels_do_not_overlap
it_summary
