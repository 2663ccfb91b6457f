"""Justifies driving's policy, the paper's ``LinearSVC(C=0.01)`` on raw HOG features
(``policy=linear_svm``): the task is learnable by it and DAgger's labels help (paper Fig. 3's
premise). Re-run it with ``python studies/driving_learnability.py --tracks 5000 5001 5002
--iterations 4 --scale both`` (development tracks).

Driving domain check: is the task learnable by a linear SVM, and does DAgger help?

For each track: D0 = the supervisor driving ``--demo-frames`` frames; then DAgger
(:class:`shiv.OnlineLearner` with :class:`shiv.AskAlways`, paper Sec. V): fit
``LinearSVC(C=0.01)``, roll it out ``--horizon`` frames, count crashes, label every visited
state with the supervisor, aggregate, refit, for ``--iterations`` labelled iterations plus
the evaluated last one (paper Fig. 3's premise). Also prints the supervisor's and constant
policies' crashes on the first roll-out's seed, and timings.

    python studies/driving_learnability.py --tracks 5000 5001 5002 --iterations 4 --scale both
    python studies/driving_learnability.py --tracks 5000 --iterations 1 --demo-frames 200 \
        --horizon 150 --scale raw                                    # quick
"""

from __future__ import annotations

import argparse

import numpy as np
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import LinearSVC

from shiv import AskAlways, LabelRequest, OnlineLearner, Supervisor, collect_demonstrations, rollout
from shiv.domains.driving import DrivingEnv
from shiv.seeding import derive_seed


class AgreementSupervisor(Supervisor):
    """The scripted supervisor, also recording how often the policy's own control at a
    labelled state equals the supervisor's label (per iteration)."""

    def __init__(self, env: DrivingEnv) -> None:
        super().__init__(env)
        self.agreement: dict[int, float] = {}

    def label(self, snapshots: list, request: LabelRequest | None = None) -> list:
        labels = super().label(snapshots, request)
        if request is not None:
            own = [request.trajectory.controls[i] for i in request.indices]
            self.agreement[request.iteration] = float(np.mean(np.equal(own, labels)))
        return labels


def make_model(scale: bool, seed: int):
    """LinearSVC(C=0.01) (seeded: liblinear visits the samples in random order), on raw or
    standardised features."""
    svc = LinearSVC(C=0.01, random_state=derive_seed(seed, "policy"))
    return make_pipeline(StandardScaler(), svc) if scale else svc


def run_track(trial: int, args: argparse.Namespace, scale: bool) -> list[float]:
    """Crashes per iteration of DAgger on track ``trial``."""
    env = DrivingEnv(trial_seed=trial, **args.env_kwargs)
    X0, U0 = collect_demonstrations(env, episodes=1, horizon=args.demo_frames, seed=trial)
    supervisor = AgreementSupervisor(env)
    learner = OnlineLearner(
        env,
        make_model(scale, trial),
        AskAlways(),
        iterations=args.iterations,
        horizon=args.horizon,
        seed=trial,
        progress=False,
        supervisor=supervisor,
    )
    history = learner.learn(X0, U0)
    for result in history:
        agreement = supervisor.agreement.get(result.iteration, float("nan"))
        print(
            f"  track {trial} scale={scale} iter {result.iteration}: n={result.n_train} "
            f"fit {result.timings['policy_fit']:.1f}s crashes {result.cost:.0f}  "
            f"agreement {agreement:.2f}",
            flush=True,
        )
    return [result.cost for result in history]


def baselines(trial: int, args: argparse.Namespace) -> dict[str, float]:
    """Crashes of the supervisor and of constant steering on the first roll-out's seed."""
    env = DrivingEnv(trial_seed=trial, **args.env_kwargs)
    seed = derive_seed(trial, "rollout", 0)
    controllers = {
        "supervisor": lambda o: env.expert_action(),
        "straight": lambda o: 1,
        "left": lambda o: 0,
    }
    return {name: rollout(env, act, args.horizon, seed).cost for name, act in controllers.items()}


def parse_setting(item: str) -> tuple[str, object]:
    """``key=value`` -> (key, int | float | str value)."""
    key, sep, value = item.partition("=")
    if not sep:
        raise SystemExit(f"--set expects KEY=VALUE, got {item!r}")
    for kind in (int, float):
        try:
            return key, kind(value)
        except ValueError:
            pass
    return key, value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tracks", type=int, nargs="+", default=[5000, 5001, 5002])
    parser.add_argument("--iterations", type=int, default=4)
    parser.add_argument("--demo-frames", type=int, default=1200)
    parser.add_argument("--horizon", type=int, default=700)
    parser.add_argument("--scale", choices=["raw", "std", "both"], default="both")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="DrivingEnv keyword argument, e.g. --set road_width=6 (repeatable)",
    )
    args = parser.parse_args()
    args.env_kwargs = dict(parse_setting(item) for item in args.set)
    scales = {"raw": [False], "std": [True], "both": [False, True]}[args.scale]
    for trial in args.tracks:
        print(
            f"track {trial} baselines (crashes in {args.horizon} frames): {baselines(trial, args)}"
        )
        for scale in scales:
            c = run_track(trial, args, scale)
            print(f"track {trial} scale={scale} crashes per iteration: {c}", flush=True)


if __name__ == "__main__":
    main()
