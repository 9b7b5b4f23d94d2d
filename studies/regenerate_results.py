"""Regenerate every committed results folder with the command that wrote it.

    python studies/regenerate_results.py [--dry-run]

Each folder under results/ that dampopt wrote records its command in its
manifest (``.dampopt-manifest.json``); this reruns those commands from the
repository root, one after another, the campaigns first (results/thesis,
results/embodiments, results/robust: their scripts), then the single-study
folders, then the sweeps (which compute only the cases their store lacks),
then the fronts (results/fronts/*: ``dampopt front``), each given its
folder explicitly (``--out results/...``): the CLI's own default is the
uncommitted ``runs/``, so results/ changes only here. Then compare with
``python studies/compare_results.py --base REV``. Exit status 1 if a command
failed.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MANIFEST = ".dampopt-manifest.json"
CAMPAIGNS = {"thesis": "python studies/reproduce_thesis.py", "embodiments": "python studies/embodiments.py",
             "robust": "python studies/robust.py"}


def commands() -> list[str]:
    out = [f"{CAMPAIGNS[name]} --out results/{name}" for name in CAMPAIGNS if (ROOT / "results" / name).is_dir()]
    for folder in sorted((ROOT / "results").glob("*")) + sorted((ROOT / "results" / "sweeps").glob("*")) \
            + sorted((ROOT / "results" / "fronts").glob("*")):
        if folder.name in CAMPAIGNS or folder.name in ("sweeps", "fronts") or not (folder / MANIFEST).is_file():
            continue
        argv = shlex.split(json.loads((folder / MANIFEST).read_text())["written_by"]["command"])
        if "--out" in argv:  # the folder it is regenerated into is this one, wherever it was first written
            del argv[argv.index("--out"):argv.index("--out") + 2]
        out.append(shlex.join([*argv, "--out", folder.relative_to(ROOT).as_posix()]))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    args = ap.parse_args(argv)
    failed = []
    for command in commands():
        print(f"$ {command}", flush=True)
        if args.dry_run:
            continue
        argv_ = shlex.split(command)
        if argv_[0] == "python":
            argv_[0] = sys.executable
        elif argv_[0] == "dampopt":
            argv_ = [sys.executable, "-m", "dampopt", *argv_[1:]]
        if subprocess.run(argv_, cwd=ROOT).returncode:
            failed.append(command)
    for command in failed:
        print(f"regenerate_results: failed: {command}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
