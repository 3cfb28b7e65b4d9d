#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# summary.sbatch - the job slurm/submit queues after a campaign's array
# (--dependency=afterok: it starts only when every run succeeded).
# Writes CAMPAIGN/summary.txt (one line per run: scenario, seed, state,
# and `metamorph inspect` of its checkpoint) and, when tools/figures.py
# exists and MM_FIGURES=1, runs it: tools/figures.py CAMPAIGN --out
# CAMPAIGN/figures (with --compare when MM_COMPARE=1: slurm/submit
# --methods). Before the comparison, as tools/study.sh does, each
# finished (COMPLETE) water or land specialist's champion is scored in the
# other environment with MM_BIN (tools/cross_score.py: cross_score.csv
# beside its checkpoint; a file that scores that champion already is
# kept); an unfinished one gets one line and no cross score, and a cross
# score that cannot be made (one line saying why) means no figures.
# Exits nonzero if a run is not complete, a cross score or the figures
# failed.
#SBATCH --job-name=metamorph-summary
set -u
campaign=${MM_CAMPAIGN:?MM_CAMPAIGN is not set (use slurm/submit)}
# MM_BIN, MM_ROOT, MM_SETUP, MM_PYTHON (this submission's settings)
# shellcheck source=/dev/null
source "${MM_CONF:-$campaign/campaign.conf}" || exit 1
if [ -n "${MM_SETUP:-}" ]; then
    # shellcheck source=/dev/null
    source "$MM_SETUP" || exit 1
fi
export HDF5_USE_FILE_LOCKING=FALSE

status=0
out=$campaign/summary.txt
{
    echo "# campaign $campaign, $(date -u +%Y-%m-%dT%H:%M:%SZ)"
    for d in "$campaign"/*/seed-*/; do
        [ -d "$d" ] || continue
        d=${d%/}
        seed=${d##*/seed-}
        scen=$(basename "$(dirname "$d")")
        if [ -f "$d/COMPLETE" ]; then
            state=complete
        else
            state=incomplete
            status=1
        fi
        restarts=$(grep -cE 'checkpointed \(exit 99\)|killed after the forwarded signal' "$d/events.log" 2>/dev/null)
        info=
        if [ -f "$d/checkpoint.h5" ]; then
            # "key   value" lines -> "key=value" for the few that matter
            info=$("$MM_BIN" inspect "$d/checkpoint.h5" 2>&1 | awk '
                /^(generations|best fitness|scenario|config hash) / {
                    k = $1; v = $NF; if ($1 == "best" || $1 == "config") k = $1 "_" $2
                    if ($1 == "generations") v = $2
                    printf "%s=%s ", k, v }')
        fi
        echo "$scen seed=$seed $state checkpoints-on-signal=${restarts:-0} $info"
    done
} >"$out"
cat "$out"

fig=$MM_ROOT/tools/figures.py
cross_scores() { # PY: every finished specialist's cross score; 1 if one could not be made
    local d m seed rc=0
    for d in "$campaign"/water/seed-*/ "$campaign"/land/seed-*/; do
        [ -d "$d" ] || continue
        d=${d%/}
        seed=${d##*/seed-}
        m=$(basename "$(dirname "$d")")
        if [ ! -f "$d/COMPLETE" ]; then
            echo "summary: $m seed $seed: not finished (no COMPLETE): no cross score"
            continue
        fi
        "$1" "$MM_ROOT/tools/cross_score.py" "$d/checkpoint.h5" --bin "$MM_BIN" ||
            { echo "summary: $m seed $seed: no cross score (the line above says why)" >&2; rc=1; }
    done
    return $rc
}
if [ "${MM_FIGURES:-1}" = 1 ] && [ -f "$fig" ]; then
    # The site's python3 (after MM_SETUP), or --python; Debian's
    # /usr/bin/python3 when the one on PATH lacks h5py or matplotlib.
    py=${MM_PYTHON:-$(command -v python3)}
    if [ -z "${MM_PYTHON:-}" ] && ! "${py:-false}" -c 'import h5py, matplotlib' 2>/dev/null &&
        [ -x /usr/bin/python3 ] && /usr/bin/python3 -c 'import h5py, matplotlib' 2>/dev/null; then
        py=/usr/bin/python3
    fi
    if ! "${py:-false}" -c 'import h5py, matplotlib' 2>/dev/null; then
        echo "summary: ${py:-python3}: no python3 with h5py and matplotlib here (give slurm/submit --python PY, or load it in --setup)" >&2
        status=1
    elif [ "${MM_COMPARE:-0}" = 1 ] && ! cross_scores "$py"; then
        echo "summary: no figures: a cross score could not be made (see above; fix it and re-submit)" >&2
        status=1
    elif compare=() && { [ "${MM_COMPARE:-0}" != 1 ] || compare=(--compare); } &&
        "$py" "$fig" "$campaign" --out "$campaign/figures" "${compare[@]}"; then
        echo "summary: figures in $campaign/figures"
    else
        echo "summary: tools/figures.py failed" >&2
        status=1
    fi
else
    echo "summary: no figures (tools/figures.py absent or --no-figures)"
fi
exit $status
