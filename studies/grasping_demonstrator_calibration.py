"""Choose the grasping demonstrator by the criterion SPEC pre-registered (DAgger only).

This script decides one default: the grasping domain's demonstrator (and supervisor), i.e.
the switches ``domain.env.wide_corridor``, ``push_while_closing``, ``close_ramp``,
``no_back_off`` and ``stall_steps`` of :class:`shiv.domains.grasping.GraspingEnv`. The
criterion, verbatim from SPEC ("Fidelity discipline", "Grasping demonstrator"): "on fresh
development trials 5100-5119, with the paper's policy (KernelRidge, RBF, scikit-learn
defaults) and D0 of one demonstration, DAgger only: the demonstrator's own success >= 0.95,
and DAgger's mean evaluation success at iteration 10 (all iterations run) >= 0.85 and >= 0.3
above the D0 policy's (labels must matter). Among the candidates that meet it, the one nearest
today's demonstrator (fewest changed rules). Report every candidate; if none meets it, keep
today's." Here: every run is ``shiv-run domain=grasping method=dagger seed=<trial>
domain.stop_cost=null`` plus the candidate's ``domain.env`` switches, every other setting the
grasping domain's default (paper scale: 10 iterations of 200 steps, 10 evaluation episodes
per policy); the D0 policy is iteration 0; the demonstrator's own success is the share of
the 10 evaluation episodes of each trial (the episodes C_sup is measured on, 200 in all) that
the demonstrator (with its human noise, as it labels) ends with the target grasped and
nothing knocked off; the means are over the 20 trials. Ties in the number of changed rules
go to the higher DAgger success at iteration 10, then to the earlier candidate in the list
below. Re-run (4,363 s for the first run, one process; resumable, a trial already in the
trials CSV is not run again, so delete that file to run every trial afresh):

    nohup .venv/bin/python studies/grasping_demonstrator_calibration.py > calib.log 2>&1 &

It writes ``studies/results/grasping_demonstrator_trials.csv`` (a row per candidate and
trial, appended as each finishes) and ``studies/results/grasping_demonstrator_candidates.csv``
(a row per candidate: name, rules changed, demonstrator success, C_base, C_sup, DAgger's
evaluation success at iterations 0, 5 and 10, labels, meets, chosen). The runs go to
``<--out>/<candidate>/seed<trial>``.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

TRIALS = tuple(range(5100, 5120))
DEMO_MIN = 0.95
DAGGER_MIN = 0.85
GAIN_MIN = 0.3
AT_ITERATION = 10
RESULTS = Path(__file__).resolve().parent / "results"
TRIALS_CSV = RESULTS / "grasping_demonstrator_trials.csv"
CANDIDATES_CSV = RESULTS / "grasping_demonstrator_candidates.csv"

#: The rules a candidate may change, as ``domain.env`` switches: their value when changed.
RULES = {
    "wide_corridor": True,  # never backwards inside a wide corridor behind the target
    "push_while_closing": True,  # closing keeps the push velocity (today: the arm stops)
    "close_ramp": True,  # close = smooth ramp of the target's place between the jaws
    "no_back_off": True,  # jaws closed on nothing open while moving on (today: back off)
    "stall_steps": 10,  # a roll-out ends after 10 steps without arm motion (today: never)
}
#: Today's value of each rule (the demonstrator before this calibration).
TODAY = {
    "wide_corridor": False,
    "push_while_closing": False,
    "close_ramp": False,
    "no_back_off": False,
    "stall_steps": None,
}
SMOOTH = ("wide_corridor", "push_while_closing", "close_ramp", "no_back_off")


@dataclass(frozen=True)
class Candidate:
    """A demonstrator: today's rules with ``rules`` changed (see :data:`RULES`)."""

    name: str
    rules: tuple[str, ...] = field(default=())

    @property
    def values(self) -> dict[str, object]:
        """Every rule's value in this demonstrator."""
        return {rule: RULES[rule] if rule in self.rules else TODAY[rule] for rule in RULES}

    @property
    def overrides(self) -> list[str]:
        """The ``shiv-run`` overrides that select this demonstrator: every rule set, so a
        candidate stays the same whatever the default is."""
        return [
            f"domain.env.{rule}={'null' if value is None else str(value).lower()}"
            for rule, value in self.values.items()
        ]


def _without(rule: str) -> tuple[str, ...]:
    return tuple(r for r in SMOOTH if r != rule)


#: Every candidate, fixed before the first calibration run, in the order they run.
CANDIDATES = (
    Candidate("today"),
    Candidate("stall", ("stall_steps",)),
    Candidate("corridor", ("wide_corridor",)),
    Candidate("smooth", SMOOTH),
    Candidate("smooth_no_corridor", _without("wide_corridor")),
    Candidate("smooth_no_push", _without("push_while_closing")),
    Candidate("smooth_no_ramp", _without("close_ramp")),
    Candidate("smooth_no_noback", _without("no_back_off")),
    Candidate("smooth_stall", (*SMOOTH, "stall_steps")),
)


def compose(candidate: Candidate | None, trial: int):
    """The run's config, composed as ``shiv-run`` composes it (``None``: the default
    demonstrator, no ``domain.env`` override)."""
    if trial not in TRIALS:
        raise ValueError(f"trial {trial} is not a calibration trial (5100-5119)")
    from hydra import compose as hydra_compose
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    from shiv.app.config import register_configs
    from shiv.app.validation import validate

    register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
        cfg = hydra_compose(
            "config",
            overrides=[
                "domain=grasping",
                "method=dagger",
                f"seed={trial}",
                "domain.stop_cost=null",
                "progress=false",
                "pictures=false",
                *(candidate.overrides if candidate is not None else []),
            ],
        )
    validate(cfg)
    return cfg


def run_trial(candidate: Candidate, trial: int, out: Path) -> dict:
    """DAgger on one trial through the app's ``run(cfg)``, and the demonstrator's own success
    on that run's evaluation episodes."""
    from shiv.app.builders import build_env
    from shiv.app.run import run
    from shiv.evaluation import supervisor_evaluation

    cfg = compose(candidate, trial)
    frame = run(cfg, output_dir=out / candidate.name / f"seed{trial}").set_index("iteration")
    env = build_env(cfg)
    demo = supervisor_evaluation(env, int(cfg.eval_episodes), int(cfg.horizon), trial)
    env.close()
    if not np.isclose(demo.mean, frame["supervisor_eval_cost"].iloc[0]):
        raise RuntimeError(f"{candidate.name} trial {trial}: C_sup differs from the run's")
    succeeded = (demo.costs == 0).mean()
    return {
        "candidate": candidate.name,
        "trial": trial,
        "demo_success": float(succeeded),
        "C_base": float(frame.loc[0, "eval_cost"]),
        "C_sup": float(demo.mean),
        **{f"success_{k}": float(frame.loc[k, "eval_success_rate"]) for k in (0, 5, 10)},
        "labels": int(frame.loc[AT_ITERATION, "states_labeled"]),
    }


def meets(row: pd.Series | dict) -> bool:
    """The criterion on one candidate's means."""
    return bool(
        row["demo_success"] >= DEMO_MIN
        and row["success_10"] >= DAGGER_MIN
        and row["success_10"] - row["success_0"] >= GAIN_MIN
    )


def table(trials: pd.DataFrame) -> pd.DataFrame:
    """A row per candidate with all its trials: the means, the verdict and the choice."""
    rows = []
    for candidate in CANDIDATES:
        mine = trials[trials.candidate == candidate.name]
        if len(mine) == 0:
            continue
        means = mine.drop(columns=["candidate", "trial"]).mean()
        row = {
            "candidate": candidate.name,
            "rules_changed": len(candidate.rules),
            "rules": "+".join(candidate.rules) or "none",
            "trials": len(mine),
            **means.to_dict(),
        }
        row["meets"] = len(mine) == len(TRIALS) and meets(row)
        rows.append(row)
    result = pd.DataFrame(rows)
    result["chosen"] = False
    if len(result) and result.meets.any():
        order = result[result.meets].sort_values(
            ["rules_changed", "success_10"], ascending=[True, False], kind="stable"
        )
        result.loc[order.index[0], "chosen"] = True
    return result


def markdown(result: pd.DataFrame) -> str:
    """The candidate table as the README and docs/domains.md show it."""
    lines = [
        "| candidate | rules changed | demonstrator success | C_base | C_sup | DAgger success "
        "at 0 | at 5 | at 10 | labels | meets |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for _, r in result.iterrows():
        name = f"`{r.candidate}`" + (" (chosen)" if r.chosen else "")
        lines.append(
            f"| {name} | {int(r.rules_changed)} | {r.demo_success:.3f} | {r.C_base:.2f} | "
            f"{r.C_sup:.2f} | {r.success_0:.3f} | {r.success_5:.3f} | {r.success_10:.3f} | "
            f"{r.labels:,.0f} | {'yes' if r.meets else 'no'} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="outputs/grasping_demonstrator_calibration")
    parser.add_argument("--only", nargs="*", help="candidate names to run (default: all)")
    parser.add_argument(
        "--markdown", action="store_true", help="print the saved table as Markdown and exit"
    )
    args = parser.parse_args(argv)
    if args.markdown:
        print(markdown(pd.read_csv(CANDIDATES_CSV)))
        return 0
    RESULTS.mkdir(parents=True, exist_ok=True)
    done = pd.read_csv(TRIALS_CSV) if TRIALS_CSV.is_file() else pd.DataFrame()
    finished = set(zip(done.get("candidate", []), done.get("trial", []), strict=True))
    todo = [
        (c, t)
        for c in CANDIDATES
        if not args.only or c.name in args.only
        for t in TRIALS
        if (c.name, t) not in finished
    ]
    print(f"{len(finished)} trials done before, {len(todo)} to run", flush=True)
    started = time.perf_counter()
    for i, (candidate, trial) in enumerate(todo, 1):
        row = run_trial(candidate, trial, Path(args.out))
        frame = pd.DataFrame([row])
        frame.to_csv(TRIALS_CSV, mode="a", header=not TRIALS_CSV.is_file(), index=False)
        elapsed = time.perf_counter() - started
        print(
            f"[{elapsed:.0f} s, {i}/{len(todo)}, ETA {elapsed / i * (len(todo) - i):.0f} s] "
            f"{candidate.name} trial {trial}: demonstrator {row['demo_success']:.2f}, "
            f"DAgger success {row['success_0']:.1f} -> {row['success_10']:.1f}, "
            f"{row['labels']} labels",
            flush=True,
        )
        result = table(pd.read_csv(TRIALS_CSV))
        result.to_csv(CANDIDATES_CSV, index=False)
        if trial == TRIALS[-1]:
            print(result.to_string(index=False, float_format=lambda v: f"{v:.3f}"), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
