"""How long the rest of a reproduction will take, from the runs it has finished (prints figures).

The progress bar's estimate assumes every run costs what the runs so far cost on average, but
the stages differ (a needle run costs less than a driving one, and the paper-scale order
runs all of Fig. 3's driving first). This script projects each stage separately: its
unfinished runs at the mean seconds of its own finished runs, else of the finished runs of
its domain, else of all finished runs; the wall time is the total over ``--workers``.

    python benchmarks/reproduction_projection.py outputs/paper
    python benchmarks/reproduction_projection.py /work/paper8/out --scale paper --workers 2
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from shiv.experiments.pipeline.plan import plan_all
from shiv.experiments.pipeline.timing import RANDOM_KINDS, run_rows
from shiv.experiments.registry import ARTIFACTS

DOMAINS = ("driving", "grasping", "needle")
#: Artifacts whose names do not say their domain.
DOMAIN_OF = {"fig6_query_selection": "driving", "table1_sigma_sensitivity": "driving"}


def domain_of(stage: str, artifact: str) -> str:
    """The domain a stage runs (its name says it; Fig. 6 and Table I are driving's)."""
    for domain in DOMAINS:
        if domain in stage:
            return domain
    return DOMAIN_OF.get(artifact, "other")


def projection(out: Path, scale: str) -> pd.DataFrame:
    """A row per stage: planned runs, finished runs, their mean seconds, and the projected
    seconds of the unfinished ones."""
    plans = plan_all([a.name for a in ARTIFACTS], scale, out / "sweeps", None, [])
    shared = {str(p.sweep_dir) for p in plans if p.kind in RANDOM_KINDS}
    found: dict[str, pd.DataFrame] = {}
    rows = []
    for plan in plans:
        key = str(plan.sweep_dir)
        if key not in found:
            found[key] = run_rows(plan.sweep_dir) if plan.sweep_dir.is_dir() else run_rows(out)
            found[key] = found[key][found[key]["run_dir"].str.startswith(key)]
        runs = found[key]
        if plan.kind in RANDOM_KINDS:
            runs = runs[runs["method"] == "random"]
        elif key in shared:
            runs = runs[runs["method"] != "random"]
        rows.append(
            {
                "stage": plan.name,
                "domain": domain_of(plan.name, plan.artifact),
                "planned": plan.n_runs,
                "finished": min(len(runs), plan.n_runs),
                "mean_s": runs["run_s"].mean() if len(runs) else float("nan"),
            }
        )
    table = pd.DataFrame(rows)
    finished = table[table["finished"] > 0]
    by_domain = (finished["mean_s"] * finished["finished"]).groupby(finished["domain"]).sum()
    by_domain /= finished.groupby("domain")["finished"].sum()
    overall = (finished["mean_s"] * finished["finished"]).sum() / finished["finished"].sum()
    estimate = table["mean_s"].fillna(table["domain"].map(by_domain)).fillna(overall)
    table["basis"] = ["own runs" if f else "domain" for f in table["finished"] > 0]
    table.loc[(table["finished"] == 0) & ~table["domain"].isin(by_domain.index), "basis"] = "all"
    table["remaining_s"] = (table["planned"] - table["finished"]) * estimate
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="the reproduction's --out directory")
    parser.add_argument("--scale", default="paper", choices=["paper", "quick"])
    parser.add_argument("--workers", type=int, default=2, help="runs at a time (cores)")
    args = parser.parse_args()
    table = projection(args.out, args.scale)
    shown = table.copy()
    shown["mean_s"] = shown["mean_s"].map(lambda v: "" if pd.isna(v) else f"{v:.1f}")
    shown["remaining_s"] = shown["remaining_s"].map(lambda v: f"{v:.0f}")
    print(shown.to_string(index=False))
    done, planned = int(table["finished"].sum()), int(table["planned"].sum())
    remaining = table["remaining_s"].sum() / args.workers
    print(
        f"\n{done}/{planned} runs finished; the rest: about {remaining / 3600:.1f} h wall "
        f"on {args.workers} workers ({table['remaining_s'].sum():.0f} run-seconds)"
    )


if __name__ == "__main__":
    main()
