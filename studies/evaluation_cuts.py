"""Decides what evaluation and audit each paper sweep computes (``eval_iterations`` and
``audit`` in ``conf/sweep/*.yaml``: only what an artifact reads) and ``domain.eval_episodes``
for driving and grasping (fewer episodes only where the figures' bands stay within 5 %: driving
stays 2; grasping's 9 passed under the first grasping demonstrator, so grasping stays 10 until
this is re-run under today's), by rules written here before any measurement; its table is
``studies/results/evaluation_cuts.csv`` and docs/domains.md's "Evaluation episodes". Re-run
the episode measurement (about 20 min on one core) with ``python studies/evaluation_cuts.py
--out outputs/studies/evaluation_cuts --csv studies/results/evaluation_cuts.csv`` (finished
runs are reused).

Compute nothing that nothing reads (issue 36, item 4), by two rules fixed before measuring.

**Rule 1: evaluate and audit only where something reads it.** A sweep computes the evaluation
episodes of an iteration's policy (``eval_cost``, ``eval_cost_se``, ``eval_<measure>``) only at
the iterations, and the audit of a roll-out (``audit_*``) only for the methods, whose values
an artifact (``experiments/artifacts/*.py``), a ``summary.csv`` quantity, the ablation table
or a REPORT or Findings sentence (``experiments/report/*.py``) reads from that sweep's runs.
What it does not compute is NaN (an evaluation skipped at an iteration) or absent (the audit,
as with ``audit=false`` before). The inventory, read from the code at this commit:

* Fig. 3-5 (``fig{3,4,5}_*``): every iteration's evaluation of DAgger, SHIV and the random
  control (curves, reductions, SHIV minus random over the online iterations, grasping's
  success and knocked-off rates); the audit of SHIV's runs only (``audit_rows``: the risky
  rate and each flag reason's enrichment, and the Findings' audit sentence). DAgger's and the
  random control's audits are read by nothing.
* The equal-budget curves (``budget_*``): every iteration's evaluation (curves, the final and
  online-mean points, minus random over the online iterations); no audit.
* Table I (``table1_sigma_sensitivity``): iteration 0's evaluation (C_base) and the last
  iteration's (the final performance, its interval), the supervisor's (C_sup), iteration 0's
  flag share and the last iteration's labels; no audit. Its sigma_r = sigma ablation reads
  the labels per sigma only, under Table I's settings.
* The sigma procedure: its grid table and the chosen bandwidths; no evaluation at any
  iteration but those it cannot skip (iteration 0 and the last: C_base and the final), no
  audit (already off).
* Fig. 6 (``fig6_query_selection``): its own experiment, which labels its one roll-out itself;
  neither setting applies.
* The ablations of Fig. 3-5: every iteration's evaluation (headline numbers, SHIV minus its
  random control); no audit. Their overrides live in ``experiments/report/ablations.py``
  (the pipeline's), so their audit cut is left to it: ``audit=false`` on each ablation stage.

The cut stands only if (a) single runs before and after, development seed 5001, quick and
paper scale, differ in no column but those the cut leaves NaN or absent
(``python -m shiv.experiments.compare`` with ``--ignore-column`` for exactly those: 0
different), and (b) a quick-scale reproduction's artifacts (every file outside ``sweeps/``:
each artifact's CSV, Markdown and PNG, ``summary.csv``, ``ablations.csv``, ``REPORT.md``) are
the same before and after. If either fails, the cut is not made.

**Rule 2: evaluation episodes.** A domain's ``eval_episodes`` is cut from today's k0 (driving
2, grasping 10) to the smallest candidate k whose band on development seeds is within 5 % of
k0's: band(k) <= 1.05 x band(k0), for DAgger and for SHIV alike. A band that is undefined
(C_base - C_sup too small to normalise by) or 0 while k0's is not (a measurement that does
not vary between seeds says nothing) fails. If no candidate passes, k0 stays. Candidates:
driving 1; grasping 1, 2, 3, 4, 5, 6, 7, 8 and 9. Measured as follows:

* Seeds: fresh development tracks and trials 5200-5219 (20 each), never used to choose
  anything before; never an evaluation seed.
* Runs: DAgger and SHIV as Fig. 3 and Fig. 4 run them (``sweep=fig3_driving`` /
  ``sweep=fig4_grasping``, paper scale, every setting the sweep's, today's k0 episodes, the
  grasping stop rule), one run at a time in this process, without the shared-work cache,
  each evaluation's per-episode costs recorded (a wrapper around
  ``shiv.evaluation.evaluate`` that adds them to the episode measures; nothing else
  changes).
* Exactness: episode i of an evaluation starts from ``evaluation_seeds(seed, k)[i]``, the same
  for every k > i, and neither the learning nor the supervisor's other episodes depend on the
  evaluation, so the first k episodes of a k0-episode run are exactly what
  ``eval_episodes=k`` would compute, for the policies and for C_sup alike.
* Band(k): per method, the mean over the online iterations 1..K of 1.96 standard deviations
  over seeds, divided by sqrt(seeds), of the normalised performance, C_base (iteration 0)
  and C_sup each the mean of the same first k episodes, runs padded as the figures pad them
  (``pad_runs``: a run stopped by the stop rule keeps its last values). This is the band of
  ``studies/eval_episode_bands.py`` and of the figures.
* Recorded: every candidate's band per method and its ratio to k0's, the verdict, and the
  evaluation's share of a run's seconds, in ``studies/results/evaluation_cuts.csv`` and
  docs/domains.md; ``conf/domain/<domain>.yaml`` changes only where the rule says so, its
  comment naming this study.

    python studies/evaluation_cuts.py --out outputs/studies/evaluation_cuts \\
        --csv studies/results/evaluation_cuts.csv
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

SEEDS = range(5200, 5220)
#: Domain -> (sweep, today's episodes, candidates).
DOMAINS = {
    "driving": ("fig3_driving", 2, (1,)),
    "grasping": ("fig4_grasping", 10, (1, 2, 3, 4, 5, 6, 7, 8, 9)),
}
METHODS = ("dagger", "shiv")
TOLERANCE = 1.05
Z = 1.96
EPISODE = "episode_cost_"
SUPERVISOR_FILE = "supervisor_episodes.csv"


def record_episodes() -> None:
    """Make every evaluation report its per-episode costs (``eval_episode_cost_<i>``) and the
    supervisor's evaluation keep its own in :data:`SUPERVISOR` (results otherwise unchanged)."""
    import shiv.app.run as app_run
    import shiv.evaluation as evaluation
    import shiv.learner as learner

    original = evaluation.evaluate

    def evaluate(env, controller, episodes, horizon, seed):
        result = original(env, controller, episodes, horizon, seed)
        per_episode = {f"{EPISODE}{i}": float(c) for i, c in enumerate(result.costs)}
        return replace(result, extras={**result.extras, **per_episode})

    def supervisor_evaluation(env, episodes, horizon, seed):
        result = evaluate(env, lambda _obs: env.expert_action(), episodes, horizon, seed)
        SUPERVISOR.append(result.costs.copy())
        return result

    learner.evaluate = evaluate
    app_run.supervisor_evaluation = supervisor_evaluation


SUPERVISOR: list[np.ndarray] = []


def run_one(domain: str, method: str, seed: int, out: Path) -> pd.DataFrame:
    """One run as the domain's figure sweep runs it (reused when finished), with the
    supervisor's per-episode evaluation costs beside it."""
    from hydra import compose, initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    from shiv.app.config import register_configs
    from shiv.app.run import run
    from shiv.app.run_identity import read_manifest, read_results
    from shiv.app.validation import validate

    sweep = DOMAINS[domain][0]
    run_dir = out / domain / method / f"seed{seed}"
    supervisor = run_dir / SUPERVISOR_FILE
    register_configs()
    GlobalHydra.instance().clear()
    overrides = [f"sweep={sweep}", f"method={method}", f"seed={seed}", "pictures=false"]
    with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
        cfg = compose("config", overrides=[*overrides, f"output_dir={run_dir}"])
    validate(cfg)
    SUPERVISOR.clear()
    results = run(cfg, output_dir=run_dir)
    if SUPERVISOR:
        costs = SUPERVISOR[0]
        pd.DataFrame({"episode": range(len(costs)), "cost": costs}).to_csv(supervisor, index=False)
    elif not supervisor.is_file():
        raise RuntimeError(f"{run_dir}: reused without {SUPERVISOR_FILE}; delete it to re-run")
    frame = read_results(run_dir / "results.csv")
    sup = pd.read_csv(supervisor)["cost"].to_numpy(float)
    columns = {f"supervisor_{EPISODE}{i}": cost for i, cost in enumerate(sup)}
    columns.update(run_dir=str(run_dir), ended_by=read_manifest(run_dir)["ended_by"])
    del results
    return pd.concat([frame, pd.DataFrame(columns, index=frame.index)], axis=1)


def with_k_episodes(frame: pd.DataFrame, k: int) -> pd.DataFrame:
    """``frame`` with ``eval_cost`` and ``supervisor_eval_cost`` the means of the first ``k``
    evaluation episodes (what ``eval_episodes=k`` computes)."""
    out = frame.copy()
    out["eval_cost"] = frame[[f"eval_{EPISODE}{i}" for i in range(k)]].mean(axis=1)
    out["supervisor_eval_cost"] = frame[[f"supervisor_{EPISODE}{i}" for i in range(k)]].mean(axis=1)
    return out


def band(frame: pd.DataFrame) -> float:
    """The figures' band: mean over the online iterations of 1.96 x SD / sqrt(seeds) of the
    normalised performance on the evaluation columns (C_base and C_sup from the same)."""
    from shiv.experiments.measures import can_normalise, pad_runs

    data = pad_runs(frame)
    c_base = data.loc[data["iteration"] == 0, "eval_cost"].mean()
    c_sup = data.groupby("seed")["supervisor_eval_cost"].first().mean()
    if not can_normalise(c_base, c_sup):
        return float("nan")
    data = data.assign(performance=(c_base - data["eval_cost"]) / (c_base - c_sup))
    online = data[data["iteration"] >= 1]
    per_iteration = online.groupby("iteration")["performance"].agg(
        lambda v: Z * v.std(ddof=1) / np.sqrt(len(v))
    )
    return float(per_iteration.mean())


def passes(width: float, reference: float) -> bool:
    """Rule 2: within 5 % of today's band, defined, and not 0 where today's is not."""
    if not (np.isfinite(width) and np.isfinite(reference)):
        return False
    if width == 0 and reference > 0:
        return False
    return bool(width <= TOLERANCE * reference)


def table(frames: dict[tuple[str, str], pd.DataFrame]) -> pd.DataFrame:
    """One row per domain, method and number of episodes: the band, its ratio to today's and
    whether it passes; then the verdict per domain (the smallest k passing for both methods)."""
    rows = []
    for domain, (_, today, candidates) in DOMAINS.items():
        for method in METHODS:
            frame = frames.get((domain, method))
            if frame is None:
                continue
            reference = band(with_k_episodes(frame, today))
            eval_share = float(frame["time_eval_s"].sum() / frame["wall_time_s"].sum())
            for k in (*candidates, today):
                width = band(with_k_episodes(frame, k))
                rows.append(
                    {
                        "domain": domain,
                        "method": method,
                        "seeds": int(frame["seed"].nunique()),
                        "eval_episodes": k,
                        "today": today,
                        "band": width,
                        "band_today": reference,
                        "ratio": width / reference,
                        "passes": passes(width, reference),
                        "eval_share_of_iterations_today": eval_share,
                    }
                )
    out = pd.DataFrame(rows)
    verdicts = {}
    for domain, (_, today, candidates) in DOMAINS.items():
        rows_of = out[(out["domain"] == domain) & (out["eval_episodes"] != today)]
        both = rows_of.groupby("eval_episodes")["passes"].agg(
            lambda v: bool(v.all()) and len(v) == len(METHODS)
        )
        passing = [k for k in candidates if both.get(k, False)]
        verdicts[domain] = min(passing) if passing else today
    out["chosen"] = out["domain"].map(verdicts)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("outputs/studies/evaluation_cuts"))
    parser.add_argument("--csv", type=Path, help="also write the table here")
    parser.add_argument("--domains", nargs="+", default=list(DOMAINS), choices=list(DOMAINS))
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    args = parser.parse_args(argv)
    record_episodes()
    frames: dict[tuple[str, str], pd.DataFrame] = {}
    for domain in args.domains:
        for method in METHODS:
            runs = []
            for seed in args.seeds:
                runs.append(run_one(domain, method, seed, args.out))
                print(f"{domain} {method} seed {seed} done", flush=True)
            frames[(domain, method)] = pd.concat(runs, ignore_index=True)
    result = table(frames)
    print(result.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    if args.csv:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        result.to_csv(args.csv, index=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
