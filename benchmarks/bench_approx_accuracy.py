"""Agreement of the Nystroem kernel path with the exact one, on real driving and needle states.

Not a test: collects real states once (cached under ``--cache``), then for each n fits SHIV,
the novelty OCSVM and MMD on the first n states of D exactly (``approx="none"``) and with
``approx="nystroem"`` for each number of components m, scores the next ``--queries`` states
and prints the share of states whose is_risky agrees, with both query rates.

Driving: D0 (the supervisor's 1,200 frames, trial seed 5000) grown DAgger-style with
``--horizon``-frame roll-outs of the LinearSVC policy, every state labelled, until D holds
max(n) + queries states; the policy SHIV splits D with is LinearSVC(C=0.01) on the n states.
Needle: roll-outs of the kernel-ridge policy fitted on D0 (trial seed 5000), every state
labelled; that D0 policy splits D (the comparison holds the split fixed between the paths).

    python benchmarks/bench_approx_accuracy.py --domain driving --n 5000 10000 20000
    python benchmarks/bench_approx_accuracy.py --domain needle --m 100 250 500 1000
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_module
from hydra.core.global_hydra import GlobalHydra

from shiv.app.config import register_configs
from shiv.app.run import build_env, build_policy
from shiv.kernels import KernelEngine
from shiv.policies import fit_policy
from shiv.rollout import policy_controller, rollout
from shiv.seeding import derive_seed
from shiv.selectors import MMD, SHIV, NoveltyOCSVM
from shiv.supervisor import Supervisor, collect_demonstrations, stack_controls


def config(domain: str, seed: int):
    register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
        return compose("config", overrides=[f"domain={domain}", f"seed={seed}"])


def collect(domain: str, seed: int, n_total: int, horizon: int, cache: Path):
    path = cache / f"{domain}_seed{seed}_{n_total}.npz"
    if path.exists():
        data = np.load(path)
        return data["X"], data["U"]
    cfg = config(domain, seed)
    env = build_env(cfg)
    X, U = collect_demonstrations(env, int(cfg.demo_episodes), int(cfg.demo_horizon), seed)
    X = np.asarray(X, dtype=np.float64)
    supervisor = Supervisor(env)
    policy = fit_policy(build_policy(cfg), X, U)
    k = 0
    while len(X) < n_total:
        if domain == "driving":
            policy = fit_policy(build_policy(cfg), X, U)
        traj = rollout(env, policy_controller(policy), horizon, derive_seed(seed, "rollout", k))
        labels = supervisor.label(list(traj.snapshots))
        X = np.vstack([X, traj.features])
        U = np.concatenate([U, stack_controls(labels).reshape(-1, *U.shape[1:])])
        k += 1
        print(f"collected {len(X)} states", flush=True)
    X, U = X[:n_total], U[:n_total]
    cache.mkdir(parents=True, exist_ok=True)
    np.savez(path, X=X, U=U)
    return X, U


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domain", default="driving", choices=["driving", "needle"])
    parser.add_argument("--seed", type=int, default=5000, help="development trial seed")
    parser.add_argument("--n", type=int, nargs="+", default=[5000, 10000, 20000])
    parser.add_argument("--m", type=int, nargs="+", default=[250, 500, 1000, 2000])
    parser.add_argument("--queries", type=int, default=700)
    parser.add_argument("--horizon", type=int, default=2000)
    parser.add_argument(
        "--cache", type=Path, default=Path(tempfile.gettempdir()) / "shiv_approx_states"
    )
    parser.add_argument("--approx-seeds", type=int, nargs="+", default=[0])
    args = parser.parse_args()
    cfg = config(args.domain, args.seed)
    X, U = collect(args.domain, args.seed, max(args.n) + args.queries, args.horizon, args.cache)
    env = build_env(cfg)
    weights = env.feature_weights
    kernel = dict(min_scale=cfg.domain.kernel.min_scale, feature_weights=weights)
    if args.domain == "needle":
        n0 = int(cfg.demo_episodes) * int(cfg.demo_horizon)
        split_policy = fit_policy(build_policy(cfg), X[:n0], U[:n0])
    selectors = {
        "shiv": lambda e: SHIV(
            sigma=cfg.domain.sigma, sigma_r=cfg.domain.sigma_r, eps=cfg.domain.eps, engine=e
        ),
        "novelty": lambda e: NoveltyOCSVM(sigma=cfg.domain.sigma, engine=e),
        "mmd": lambda e: MMD(sigma=cfg.domain.sigma, engine=e),
    }
    print(
        "| domain | n | selector | m | approx seed | agreement | exact rate | approx rate "
        "| exact s | approx s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n in args.n:
        D, DU = X[:n], U[:n]
        Q = X[n : n + args.queries]
        policy = fit_policy(build_policy(cfg), D, DU) if args.domain == "driving" else split_policy
        for name, make in selectors.items():
            start = time.perf_counter()
            exact = make(KernelEngine(approx="none", **kernel)).fit(D, DU, policy).is_risky(Q)
            t_exact = time.perf_counter() - start
            for m in args.m:
                for s in args.approx_seeds:
                    start = time.perf_counter()
                    engine = KernelEngine(
                        approx="nystroem", n_components=m, approx_seed=s, **kernel
                    )
                    approx = make(engine).fit(D, DU, policy).is_risky(Q)
                    t_approx = time.perf_counter() - start
                    print(
                        f"| {args.domain} | {n} | {name} | {m} | {s} | "
                        f"{np.mean(exact == approx):.4f} | {exact.mean():.3f} | "
                        f"{approx.mean():.3f} | {t_exact:.1f} | {t_approx:.1f} |",
                        flush=True,
                    )


if __name__ == "__main__":
    main()
