"""Workflow steps as commands (called by the Snakemake rules):

  python -m isfaa.campaign runs CAMPAIGN.yaml            one line per run: path, parameters
  python -m isfaa.campaign warm CAMPAIGN.yaml --scene S  compile the scene's kernels first (warm.py)
  python -m isfaa.campaign collect CAMPAIGN.yaml --results DIR --out summary.csv  (+ verdict.md)
  python -m isfaa.campaign plots CAMPAIGN.yaml --results DIR --summary summary.csv
         --front F.png --stability S.png --energy E.png --histories H.png
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .collect import read_csv, write_summary
from .plan import load_campaign, plan_campaign
from .plots import plot_all
from .schema import CampaignError
from .warm import warm_up


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m isfaa.campaign")
    sub = ap.add_subparsers(dest="command", required=True)
    runs = sub.add_parser("runs")
    runs.add_argument("campaign")
    warm = sub.add_parser("warm")
    warm.add_argument("campaign")
    warm.add_argument("--scene", required=True)
    col = sub.add_parser("collect")
    col.add_argument("campaign")
    col.add_argument("--results", required=True)
    col.add_argument("--out", required=True)
    pl = sub.add_parser("plots")
    pl.add_argument("campaign")
    for opt in ("--results", "--summary", "--front", "--stability", "--energy", "--histories"):
        pl.add_argument(opt, required=True)
    args = ap.parse_args(argv)
    try:
        planned = plan_campaign(load_campaign(args.campaign))
    except CampaignError as err:
        print(f"isfaa: error: {err}", file=sys.stderr)
        return 2
    if args.command == "runs":
        for run in planned.values():
            print(f"{run.path}\t{run.scene} {run.set_args()}")
    elif args.command == "warm":
        print(f"{warm_up(planned.values(), args.scene)} warm-up runs of {args.scene}")
    elif args.command == "collect":
        rows = write_summary(planned, Path(args.results), Path(args.out))
        print(f"{len(rows)} runs -> {args.out}")
    else:
        plot_all(read_csv(Path(args.summary)), Path(args.results), Path(args.front), Path(args.stability),
                 Path(args.energy), Path(args.histories))
    return 0


if __name__ == "__main__":
    sys.exit(main())
