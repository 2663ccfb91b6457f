"""Policy fit time on driving data: LinearSVC vs GramLinearSVC (dual on a shared Gram cache).

Data: D0 = the supervisor driving ``--demo`` frames on track ``--track``; then a DAgger run
(:class:`shiv.OnlineLearner` with :class:`shiv.AskAlways`, GramLinearSVC on a shared
GramCache): ``--iterations`` times fit, roll it out ``--horizon`` frames, label every
visited state with the supervisor, aggregate; the last policy's roll-out is evaluated, not
labelled. Held out: ``--heldout`` supervisor frames from another episode seed plus the
states of that last roll-out, supervisor-labelled.

Part 1 fits both estimators on the first n aggregated rows for each ``--sizes`` n (fresh
private cache: the cost of computing X X^T from scratch is included). Part 2 replays the
DAgger sequence of data sets with one shared cache (per-fit time, the cache's new-row
cost included), and three query-by-committee members per iteration (clones fitted on 80 %
subsets), for cache dtypes float64 and float32; ``--linear-dagger`` also times LinearSVC on
the sequence (in the float64 pass; slow: 30-90 s a fit).

    python benchmarks/bench_policy.py                       # sizes 1200 2500 4000
    python benchmarks/bench_policy.py --linear-dagger       # + LinearSVC on the sequence
    python benchmarks/bench_policy.py --sizes 300 600 --iterations 2 --horizon 200  # quick
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from sklearn.base import clone
from sklearn.svm import LinearSVC

from shiv import AskAlways, LabelRequest, OnlineLearner, Supervisor, collect_demonstrations, rollout
from shiv.domains.driving import DrivingEnv
from shiv.policies.gram_svm import GramCache, GramLinearSVC
from shiv.seeding import derive_seed
from shiv.supervisor import stack_controls


class RecordingSupervisor(Supervisor):
    """The scripted supervisor, keeping the states it labelled and its labels, in order."""

    def __init__(self, env: DrivingEnv) -> None:
        super().__init__(env)
        self.states: list[np.ndarray] = []
        self.labels: list[int] = []

    def label(self, snapshots: list, request: LabelRequest | None = None) -> list:
        labels = super().label(snapshots, request)
        self.states.append(request.trajectory.features[request.indices])
        self.labels.extend(labels)
        return labels


def timed_fit(estimator, X: np.ndarray, U: np.ndarray):
    start = time.perf_counter()
    fitted = estimator.fit(X, U)
    return fitted, time.perf_counter() - start


def accuracy(policy, X: np.ndarray, U: np.ndarray) -> float:
    return float(np.mean(policy.predict(X) == U))


def dagger_sequence(args: argparse.Namespace, env: DrivingEnv) -> tuple[list[int], tuple]:
    """Data set sizes of the DAgger run, its rows (float64 states, supervisor labels) and the
    states and supervisor labels of the last policy's (evaluated) roll-out."""
    X0, U0 = collect_demonstrations(env, episodes=1, horizon=args.demo, seed=args.track)
    supervisor = RecordingSupervisor(env)
    learner = OnlineLearner(
        env,
        GramLinearSVC(C=args.C, gram_cache=GramCache()),
        AskAlways(),
        iterations=args.iterations,
        horizon=args.horizon,
        seed=args.track,
        progress=False,
        supervisor=supervisor,
    )
    history = learner.learn(X0, U0)
    X = np.vstack([X0, *supervisor.states])
    U = np.concatenate([U0, stack_controls(supervisor.labels)])
    last = history[-1].trajectory
    U_last = stack_controls(Supervisor(env).label(last.snapshots))
    return [result.n_train for result in history], (X, U, last.features, U_last)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--track", type=int, default=0)
    parser.add_argument("--C", type=float, default=0.01)
    parser.add_argument("--demo", type=int, default=1200)
    parser.add_argument("--horizon", type=int, default=700)
    parser.add_argument("--iterations", type=int, default=6)
    parser.add_argument("--heldout", type=int, default=1000)
    parser.add_argument("--sizes", type=int, nargs="*", default=[1200, 2500, 4000])
    parser.add_argument("--members", type=int, default=3)
    parser.add_argument("--linear-dagger", action="store_true")
    parser.add_argument("--skip-linear", action="store_true", help="no LinearSVC at all")
    args = parser.parse_args()

    env = DrivingEnv(trial_seed=args.track)
    start = time.perf_counter()
    sizes, (X, U, X_pol, U_pol) = dagger_sequence(args, env)
    held_out = rollout(
        env, lambda _obs: env.expert_action(), args.heldout, derive_seed(args.track, "heldout")
    )
    X_sup, U_sup = held_out.features, stack_controls(held_out.controls)
    X_test, U_test = np.vstack([X_sup, X_pol]), np.concatenate([U_sup, U_pol])
    print(
        f"data: track {args.track}, DAgger sizes {sizes}, held-out {X_test.shape[0]} "
        f"({args.heldout} supervisor + {X_pol.shape[0]} policy states), d = {X.shape[1]}, "
        f"classes {np.bincount(U).tolist()}; generated in {time.perf_counter() - start:.1f} s"
    )

    print("\n== fit from scratch (first n aggregated rows) ==")
    print(f"{'n':>6} {'LinearSVC s':>12} {'acc':>6} {'Gram s':>8} {'acc':>6}")
    for n in args.sizes:
        if n > X.shape[0]:
            print(f"{n:>6} skipped: only {X.shape[0]} rows")
            continue
        gram, t_gram = timed_fit(GramLinearSVC(C=args.C), X[:n], U[:n])
        if args.skip_linear:
            lin_cols = f"{'-':>12} {'-':>6}"
        else:
            lin, t_lin = timed_fit(
                LinearSVC(C=args.C, random_state=derive_seed(args.track, "policy")), X[:n], U[:n]
            )
            lin_cols = f"{t_lin:>12.1f} {accuracy(lin, X_test, U_test):>6.3f}"
        print(f"{n:>6} {lin_cols} {t_gram:>8.2f} {accuracy(gram, X_test, U_test):>6.3f}")

    rng = np.random.default_rng(derive_seed(args.track, "committee"))
    caches = {}
    for dtype in ("float64", "float32"):
        print(f"\n== DAgger sequence, shared GramCache(dtype={dtype!r}) ==")
        print(f"{'n':>6} {'policy s':>9} {'members s':>10} {'acc':>6}", end="")
        linear = args.linear_dagger and dtype == "float64"
        print(f" {'LinearSVC s':>12} {'acc':>6}" if linear else "")
        cache = caches[dtype] = GramCache(dtype=dtype)
        template = GramLinearSVC(C=args.C, gram_cache=cache)
        total_policy = total_members = total_linear = 0.0
        for n in sizes:
            policy, t_policy = timed_fit(clone(template), X[:n], U[:n])
            start = time.perf_counter()
            for _ in range(args.members):
                rows = np.sort(rng.choice(n, size=int(np.ceil(0.8 * n)), replace=False))
                clone(policy).fit(X[rows], U[rows])
            t_members = time.perf_counter() - start
            total_policy += t_policy
            total_members += t_members
            acc = accuracy(policy, X_test, U_test)
            line = f"{n:>6} {t_policy:>9.2f} {t_members:>10.2f} {acc:>6.3f}"
            if linear:
                lin, t_lin = timed_fit(
                    LinearSVC(C=args.C, random_state=derive_seed(args.track, "policy")),
                    X[:n],
                    U[:n],
                )
                total_linear += t_lin
                line += f" {t_lin:>12.1f} {accuracy(lin, X_test, U_test):>6.3f}"
            print(line)
        print(
            f"total: policy fits {total_policy:.1f} s, committee fits {total_members:.1f} s"
            + (f", LinearSVC {total_linear:.1f} s" if linear else "")
            + f"; cache holds {len(cache)} rows, {cache.nbytes / 1e9:.2f} GB"
        )
    exact, approx = caches["float64"].gram(X), caches["float32"].gram(X)
    error = np.abs(approx - exact).max() / np.abs(exact).max()
    print(f"\nfloat32 cache: max |G32 - G64| / max |G64| = {error:.1e}")


if __name__ == "__main__":
    main()
