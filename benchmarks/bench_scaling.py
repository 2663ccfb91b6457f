"""SHIV's cost against |D|: exact vs Nystroem kernel path, time and peak memory per n.

Not a test: for each n and path, one fresh subprocess builds n synthetic states shaped like
the driving domain's compact HOG (d = 2,025 float32 columns, non-negative, clustered, with
compact-HOG-like ``feature_weights``; above 200,000 rows written block by block to a
memory map under ``--tmp`` so that D itself need not fit in memory), labels them with a
noisy linear rule, fits SHIV (sigma = sigma_r = 200, nu = 0.1, nu_r = 1e-3, eps = 0 for the
0-1 loss of a LinearSVC fitted on a 2,000-state subsample, so |D_r| ~ 6 % of D) and scores a
700-state roll-out. Prints time (fit + score) and the child's peak resident memory
(ru_maxrss: includes D itself and, for a memory map, its resident pages), then the growth
exponent of time in n fitted per path (log-log least squares). The child turns NumPy's
huge-page hint off as ``shiv-run`` does (:func:`shiv.app.memory.prefer_small_pages`); a child
that dies is reported with its exit status or signal (SIGKILL: the kernel's OOM killer).

``--real FILE.npz`` (arrays X, U, e.g. the driving states cached by
``benchmarks/bench_approx_accuracy.py``) uses real states instead: D is the first n rows
(n up to len(X) - 700), the roll-out the 700 after them, the feature weights and kernel
parameters the driving domain's.

    python benchmarks/bench_scaling.py                         # n = 5k, 20k, 100k, 1M
    python benchmarks/bench_scaling.py --n 5000 20000 --paths exact nystroem
    python benchmarks/bench_scaling.py --n 5000 10000 20000 \
        --real CACHE/driving_seed5000_20700.npz   # CACHE: bench_approx_accuracy.py --cache
"""

from __future__ import annotations

import argparse
import json
import resource
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

D_COLS = 2025
MEMMAP_ABOVE = 200_000
GEN_BLOCK = 5_000


def hog_like_block(rng: np.random.Generator, n: int, centres, proj, weights) -> np.ndarray:
    latent = centres[rng.integers(0, len(centres), n)] + 0.7 * rng.normal(size=(n, 12))
    X = latent @ proj + 1.5 * rng.normal(size=(n, D_COLS))
    np.maximum(X, 0.0, out=X)
    X[:, : D_COLS // 50] = 0.0
    X *= np.sqrt(weights)
    return X.astype(np.float32)


def make_data(n: int, seed: int, tmp: Path):
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(6, 12))
    proj = np.abs(rng.normal(size=(12, D_COLS)))
    weights = rng.integers(1, 25, size=D_COLS).astype(np.float64)
    w = rng.normal(size=D_COLS)
    total = n + 700
    if n > MEMMAP_ABOVE:
        tmp.mkdir(parents=True, exist_ok=True)
        X = np.lib.format.open_memmap(
            tmp / f"scaling_{n}.npy", mode="w+", dtype=np.float32, shape=(total, D_COLS)
        )
    else:
        X = np.empty((total, D_COLS), dtype=np.float32)
    # Small blocks, so that making the data does not set the peak the benchmark reports.
    for start in range(0, total, GEN_BLOCK):
        stop = min(start + GEN_BLOCK, total)
        X[start:stop] = hog_like_block(rng, stop - start, centres, proj, weights)
    score = np.concatenate([X[s : s + GEN_BLOCK] @ w for s in range(0, total, GEN_BLOCK)])
    U = (score > np.median(score)).astype(int)
    flip = rng.random(total) < 0.05
    U[flip] = 1 - U[flip]
    return X, U, weights


def real_data(n: int, real: Path):
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_approx_accuracy import config

    from shiv.app.run import build_env

    data = np.load(real)
    X, U = data["X"], data["U"]
    if n + 700 > len(X):
        raise SystemExit(f"{real} holds {len(X)} states: n <= {len(X) - 700}")
    X = np.ascontiguousarray(X[: n + 700], dtype=np.float32)
    weights = build_env(config("driving", 5000)).feature_weights
    return X, U[: n + 700], weights


def child(n: int, path: str, seed: int, tmp: Path, m: int, real: Path | None) -> dict:
    from sklearn.svm import LinearSVC

    from shiv.app.memory import prefer_small_pages
    from shiv.kernels import KernelEngine
    from shiv.selectors import SHIV

    prefer_small_pages()
    X, U, weights = make_data(n, seed, tmp) if real is None else real_data(n, real)
    D, DU, Q = X[:n], U[:n], np.asarray(X[n:])
    sub = np.random.default_rng(seed + 1).choice(n, min(n, 2000), replace=False)
    policy = LinearSVC(C=0.01, random_state=0).fit(np.asarray(D[np.sort(sub)]), DU[np.sort(sub)])
    approx = {"exact": "none", "nystroem": "nystroem", "auto": "auto"}[path]
    engine = KernelEngine(approx=approx, n_components=m, feature_weights=weights)
    start = time.perf_counter()
    shiv = SHIV(sigma=200.0, sigma_r=200.0, engine=engine).fit(D, DU, policy)
    fitted = time.perf_counter()
    risky = shiv.is_risky(Q)
    done = time.perf_counter()
    return {
        "n": n,
        "path": path,
        "fit_s": fitted - start,
        "score_s": done - fitted,
        "total_s": done - start,
        "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20,
        "engine_gb": engine.nbytes / 2**30,
        "query_rate": float(risky.mean()),
        "d_r": int((shiv.labels_ == -1).sum()),
        "solvers": [getattr(ls, "solver", "exact") for ls in (shiv.g_s_, shiv.g_r_) if ls],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[5000, 20000, 100000, 1000000])
    parser.add_argument("--paths", nargs="+", default=["exact", "nystroem"])
    parser.add_argument("--exact-max", type=int, default=20000, help="largest n run exactly")
    parser.add_argument("--m", type=int, default=500, help="Nystroem components")
    parser.add_argument("--seed", type=int, default=5000)
    parser.add_argument(
        "--tmp", type=Path, default=Path(tempfile.gettempdir()) / "shiv_bench_scaling"
    )
    parser.add_argument("--real", type=Path, default=None, help="real states (npz: X, U)")
    parser.add_argument("--child", nargs=2, metavar=("N", "PATH"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        out = child(int(args.child[0]), args.child[1], args.seed, args.tmp, args.m, args.real)
        print("RESULT " + json.dumps(out), flush=True)
        return
    rows = []
    print(
        "| n | path | fit + score (s) | fit (s) | score (s) | peak RSS (GB) | engine (GB) | "
        "query rate | solvers (g_s, g_r) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for n in args.n:
        for path in args.paths:
            if path == "exact" and n > args.exact_max:
                continue
            cmd = [
                sys.executable,
                __file__,
                "--child",
                str(n),
                path,
                "--seed",
                str(args.seed),
                "--tmp",
                str(args.tmp),
                "--m",
                str(args.m),
                *(["--real", str(args.real)] if args.real else []),
            ]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            line = [x for x in proc.stdout.splitlines() if x.startswith("RESULT ")]
            if not line:
                code = proc.returncode
                how = f"signal {signal.Signals(-code).name}" if code < 0 else f"exit {code}"
                print(f"| {n} | {path} | failed ({how}): {proc.stderr[-300:]!r} |", flush=True)
                continue
            r = json.loads(line[-1][7:])
            rows.append(r)
            print(
                f"| {n:,} | {path} | {r['total_s']:.1f} | {r['fit_s']:.1f} | "
                f"{r['score_s']:.2f} | {r['peak_rss_gb']:.2f} | {r['engine_gb']:.3f} | "
                f"{r['query_rate']:.3f} | {', '.join(r['solvers'])} |",
                flush=True,
            )
    for path in args.paths:
        pts = [(r["n"], r["total_s"]) for r in rows if r["path"] == path]
        if len(pts) >= 2:
            slope = np.polyfit(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]), 1)[0]
            print(
                f"growth exponent of time, {path}: n^{slope:.2f} over n = "
                f"{', '.join(f'{p[0]:,}' for p in pts)}"
            )
    for f in args.tmp.glob("scaling_*.npy"):
        f.unlink()


if __name__ == "__main__":
    main()
