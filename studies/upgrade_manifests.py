"""Upgrade old-format results manifests (file names) to checksums, in place, once.

    python studies/upgrade_manifests.py [FOLDER ...]   (default: every folder under results/)

dampopt now replaces a folder only if every file in it still has the sha256
its manifest records (docs/results.md); a manifest of the old format (a list
of names) is refused as a target. A folder dampopt wrote and nobody changed
since (the committed results/, unchanged in git) is upgraded by this script:
it checksums the files the old manifest names, and refuses a folder holding a
file it does not name, or missing one (move such a folder away instead).
Sub-folders (a campaign's studies) are upgraded before their parent. A folder already upgraded is left as
it is, so a rerun changes nothing. Exit status 1 if any folder was refused.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dampopt.results.output import MANIFEST, TargetError, read_manifest, upgrade_manifest

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="*", type=Path, help="results folders or trees holding them (default: results/)")
    args = ap.parse_args(argv)
    found = {m.parent for top in (args.folders or [ROOT / "results"]) for m in [top / MANIFEST, *top.rglob(MANIFEST)]
             if m.is_file()}
    refused = 0
    for folder in sorted(found, key=lambda f: (-len(f.parts), f)):  # the deepest first
        try:
            if read_manifest(folder) is not None:  # the current format: a rerun changes nothing
                print(f"{folder}: already upgraded")
                continue
        except TargetError:  # the old format, which read_manifest refuses: upgrade it
            pass
        try:
            print(f"{folder}: upgraded ({upgrade_manifest(folder)})")
        except TargetError as err:
            refused += 1
            print(f"upgrade_manifests: {err}", file=sys.stderr)
    return 1 if refused else 0


if __name__ == "__main__":
    sys.exit(main())
