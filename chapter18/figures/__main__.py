"""``python -m chapter18.figures [--list] [--only LABEL ...] [--outdir DIR]``: write the figures."""

from __future__ import annotations

import argparse
import sys
import time

from chapter18 import figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m chapter18.figures", description=__doc__)
    parser.add_argument("--list", action="store_true", help="print the registered labels and exit")
    parser.add_argument("--only", action="append", metavar="LABEL", help="write only this label")
    parser.add_argument("--outdir", default=None, help="output folder (default: the repo's figures/)")
    args = parser.parse_args(argv)

    if args.list:
        for label in figures.labels():
            print(f"{label:40s} {figures.spec(label).caption}")
        return 0
    chosen = args.only or figures.labels()
    for label in chosen:
        try:
            figures.spec(label)
        except ValueError as exc:
            parser.error(str(exc))
    for label in chosen:
        start = time.perf_counter()
        paths = figures.save(label, args.outdir)
        names = " ".join(p.name for p in paths)
        print(f"{label:40s} {time.perf_counter() - start:5.1f} s  {names}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
