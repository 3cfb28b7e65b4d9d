#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""cross_score.py - a water or land specialist's champion scored in the
other environment (the cost of malleability, docs/baselines.md).

    /usr/bin/python3 tools/cross_score.py PATH... [--bin METAMORPH]

METAMORPH defaults to build/metamorph of the source tree, or for an
installed copy (PREFIX/share/metamorph/tools) PREFIX/bin/metamorph.

PATH is a checkpoint.h5 or a folder searched for them (a campaign). Each
run whose root attribute `scenario` is water or land (a specialist:
`[eval] scenario = water|land`) has the champion of the last generation
in its /history (the genome whose distance figures.py --compare tables)
scored twice with `metamorph eval`, under the run's own resolved config
(the checkpoint's `config_resolved`: its seed, its development, every
--set it ran with):

  as it is                          must give the history's distance bit
                                    for bit (else the file is not written)
  --set eval.scenario=OTHER         the cross score: the same genome, the
                                    same development (the same cells and
                                    point masses, checked), the other scene

and the result is written next to the checkpoint:

  cross_score.genome   the champion scored (metamorph export --genome ID)
  cross_score.csv      a header and one row: method (the run's line,
                       e.g. water), seed, generation (numbered from 0),
                       genome_id, config_hash (the checkpoint's), scene,
                       distance (its own environment's, L), cross_scene,
                       cross_distance (L), cross_flags (eval's flags),
                       cells, masses (the scored body's, the same in both)

A file that already scores the checkpoint's last champion (same
generation, genome and config hash; its genome file beside it) is kept; one of an earlier generation
(the run was extended) is replaced. A cross_score.csv that is not one
(another header, a bad field) stops with one line and is left as it is.
Other runs (metamorphs, the generalist: scored in both environments
already) are skipped. One line per run on stdout; exit 0, 2 for a bad
file or input (one line on stderr), 1 when metamorph fails.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.dont_write_bytecode = True
import figures as F  # noqa: E402  read_history, the cross-score file's layout
import mm_schema as S  # noqa: E402


class RunError(Exception):
    """metamorph failed (exit 1)."""


def champion_of(path):
    """(seed, config_hash, config_resolved text, last generation's champion id)
    of a checkpoint, read after figures.read_history's checks."""
    import h5py
    with h5py.File(path, "r") as f:
        for a in (S.ATTR_CONFIG_RESOLVED, S.ATTR_CONFIG_HASH):
            if a not in f.attrs:
                raise F.FigError(f"{path}: root attribute {a} is missing")
        resolved = F.attr_str(f.attrs[S.ATTR_CONFIG_RESOLVED])
        chash = F.attr_str(f.attrs[S.ATTR_CONFIG_HASH])
        ids = f"{S.GROUP_HISTORY_CHAMPION}/genome_id"
        if ids not in f:
            raise F.FigError(f"{path}: dataset /{ids} is missing")
        gid = f[ids][()]
        if len(gid) != len(f[S.GROUP_HISTORY][S.HISTORY_GENERATION]):
            raise F.FigError(f"{path}: /{ids} has {len(gid)} rows, /history/generation "
                             f"{len(f[S.GROUP_HISTORY][S.HISTORY_GENERATION])}")
    seed = F.config_value(resolved, "run", "seed")
    if seed is None or not seed.isdigit():
        raise F.FigError(f"{path}: config_resolved has no [run] seed (an integer)")
    return int(seed), chash, resolved, int(gid[-1])


def run(cmd):
    """stdout of a metamorph command; RunError with its stderr's line."""
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        why = (p.stderr.strip().splitlines() or [f"exit {p.returncode}"])[-1]
        raise (F.FigError if p.returncode == 2 else RunError)(f"{' '.join(cmd[:2])}: {why}")
    return p.stdout


def eval_lines(text):
    return dict(line.split("=", 1) for line in text.splitlines() if "=" in line)


def score(path, binary, out=sys.stdout):
    """Writes (or keeps) the cross_score.csv of one checkpoint; one line on out."""
    key, stages, _sel, data = F.read_history(path)
    scenario = key if _sel == "fitness" else key.rsplit("-", 1)[0]
    here = os.path.dirname(path)
    if scenario not in F.OTHER_SCENE:
        print(f"cross: {path}: {key} is not a water or land specialist: skipped", file=out)
        return
    k = F.specialist_stage({"key": key, "selection": _sel, "stages": stages})
    if k is None:
        raise F.FigError(f"{path}: scenario {scenario} with stages {stages}: expected one scored stage")
    seed, chash, resolved, gid = champion_of(path)
    gen = int(data[F.GEN][-1])
    own = float(data[f"best_stage_distance_{k + 1}"][-1])
    csv = os.path.join(here, F.CROSS_FILE)
    if os.path.exists(csv):
        r = F.read_cross(csv)
        if ((r["generation"], r["genome_id"], r["config_hash"], r["method"]) == (gen, gid, chash, key)
                and os.path.isfile(os.path.join(here, F.CROSS_GENOME))):
            print(f"cross: {csv}: scores generation {gen}'s champion (genome {gid}): kept", file=out)
            return
        if r["config_hash"] != chash or r["method"] != key or r["generation"] > gen:
            raise F.FigError(f"{csv}: scores {r['method']} generation {r['generation']} of config "
                             f"{r['config_hash']}, not this checkpoint ({key}, generation {gen}, "
                             f"config {chash}): left as it is")
        stale = (f" (it scored generation {r['generation']}: replaced)" if r["generation"] != gen
                 else f" ({F.CROSS_GENOME} was missing: rescored)")
    else:
        stale = ""
    other = F.OTHER_SCENE[scenario]
    with tempfile.TemporaryDirectory(prefix=".cross-", dir=here) as tmp:
        cfg = os.path.join(tmp, "run.ini")
        with open(cfg, "w") as f:
            f.write(resolved)
        genome = os.path.join(tmp, "champion.genome")
        run([binary, "export", path, "--genome", str(gid), "--out", genome])
        a = eval_lines(run([binary, "eval", cfg, "--genome", genome, "--generation", str(gen)]))
        b = eval_lines(run([binary, "eval", cfg, "--genome", genome, "--generation", str(gen),
                            "--set", f"eval.scenario={other}"]))
        st = f"stage{k + 1}_"
        if a.get("genome_id") != str(gid) or float(a.get(st + "distance", "nan")) != own:
            raise F.FigError(f"{path}: genome {gid} re-scored under the run's config goes "
                             f"{a.get(st + 'distance')} L {F.scene_where(scenario)}, the history says {own!r} "
                             f"(generation {gen}): no cross score written")
        want = [(other if scene == scenario else scene, steps) for scene, steps in stages]
        if F.parse_stages(path, b.get("stages", "")) != want:
            raise F.FigError(f"{path}: the cross life is {b.get('stages')!r}, expected {want}")
        same = ["cells_created"] + [f"stage{j + 1}_{c}" for j in range(len(stages))
                                    for c in ("cells", "added", "removed", "masses")]
        if any(a.get(c) != b.get(c) for c in same):
            diff = next(c for c in same if a.get(c) != b.get(c))
            raise F.FigError(f"{path}: genome {gid} develops another body for {other} ({diff} "
                             f"{a.get(diff)} against {b.get(diff)}): no cross score written")
        row = [key, seed, gen, gid, chash, scenario, a[st + "distance"], other, b[st + "distance"],
               b[st + "flags"], a[st + "cells"], a[st + "masses"]]
        part = os.path.join(tmp, F.CROSS_FILE)
        with open(part, "w") as f:
            f.write(",".join(F.CROSS_COLUMNS) + "\n" + ",".join(str(x) for x in row) + "\n")
        F.read_cross(part)  # what figures.py will read
        shutil.copyfile(genome, os.path.join(tmp, "g.part"))
        os.replace(os.path.join(tmp, "g.part"), os.path.join(here, F.CROSS_GENOME))
        os.replace(part, csv)
    print(f"cross: {csv}: generation {gen}'s champion (genome {gid}) {a[st + 'distance']} L "
          f"{F.scene_where(scenario)}, {b[st + 'distance']} L {F.scene_where(other)} (cross score){stale}",
          file=out)


def main(argv):
    ap = argparse.ArgumentParser(description="specialists' champions scored in the other environment")
    ap.add_argument("paths", nargs="+", metavar="PATH", help="checkpoint.h5 or a folder holding them")
    tools = os.path.dirname(os.path.abspath(__file__))
    default_bin = os.path.join(tools, "..", "build", "metamorph")
    if not os.access(default_bin, os.X_OK):  # an installed copy: PREFIX/share/metamorph/tools
        default_bin = os.path.normpath(os.path.join(tools, "..", "..", "..", "bin", "metamorph"))
    ap.add_argument("--bin", default=default_bin,
                    help="the metamorph binary (default build/metamorph, or PREFIX/bin/metamorph)")
    args = ap.parse_args(argv)
    if not os.access(args.bin, os.X_OK):
        raise F.FigError(f"{args.bin}: no metamorph binary (run make, or give --bin)")
    found = []
    for p in args.paths:
        found += [p] if os.path.isfile(p) else F.find_checkpoints(p)
    for p in found:
        score(p, args.bin)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except F.FigError as e:
        print(f"cross_score.py: {e}", file=sys.stderr)
        sys.exit(2)
    except RunError as e:
        print(f"cross_score.py: {e}", file=sys.stderr)
        sys.exit(1)
    except ImportError as e:
        print(f"cross_score.py: {e} (install python3-h5py python3-numpy)", file=sys.stderr)
        sys.exit(2)
