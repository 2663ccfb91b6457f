"""Joblib workers x BLAS threads on the same slice of runs (not a test: prints figures).

Runs one slice of quick runs (default: driving and needle, DAgger and SHIV, development
seeds 5000-5001: 8 runs) as a ``shiv-run -m`` sweep through the joblib launcher, once per
setting ``workers x threads`` (``hydra.launcher.n_jobs`` and ``OMP_NUM_THREADS`` /
``OPENBLAS_NUM_THREADS`` / ``MKL_NUM_THREADS`` in the workers' environment), each time into
a fresh directory (nothing reused, no shared-work cache), the settings interleaved round by
round so that a change in the machine's load hits them alike. Prints per setting the median
and minimum wall seconds of the sweep, the runs' summed seconds (one process each, from
their job start to their manifest), and the ratio of the median to the baseline's (the
first setting) side by side. It also prints the BLAS threads a worker of each setting
really has (threadpoolctl), since joblib's loky workers get ``cores // n_jobs`` threads
unless the environment says otherwise.

    python benchmarks/workers_threads.py                       # 2x1 (baseline), 2x2, 1x2
    python benchmarks/workers_threads.py --rounds 3 --settings 2x1,2x2,1x2,1x1
    python benchmarks/workers_threads.py --slice domain=needle method=dagger,shiv seed=5000,5001
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from shiv.experiments.pipeline.timing import run_rows

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
DEFAULT_SLICE = (
    "domain=driving,needle",
    "method=dagger,shiv",
    "seed=5000,5001",
    "scale=quick",
)
PROBE = """
import sys
from joblib import Parallel, delayed

def pools(_):
    import numpy, sklearn.svm
    from threadpoolctl import threadpool_info
    return sorted({f"{i['internal_api']}:{i['num_threads']}" for i in threadpool_info()})

(found,) = Parallel(n_jobs=int(sys.argv[1]), backend="loky")(delayed(pools)(0) for _ in [0])
print(" ".join(found))
"""


def parse_setting(text: str) -> tuple[int, int]:
    """``"2x1"`` -> (2 workers, 1 BLAS thread each)."""
    workers, _, threads = text.partition("x")
    try:
        setting = int(workers), int(threads)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"setting {text!r} is not WORKERSxTHREADS, e.g. 2x1"
        ) from None
    if min(setting) < 1:
        raise argparse.ArgumentTypeError(f"setting {text!r}: workers and threads must be >= 1")
    return setting


def worker_env(threads: int) -> dict[str, str]:
    """This process's environment with every BLAS / OpenMP thread count set to ``threads``."""
    return {**os.environ, **{var: str(threads) for var in THREAD_VARIABLES}}


def default_env() -> dict[str, str]:
    """This process's environment without any thread count: what the reproduction's
    workers get today (joblib's loky then gives each ``cores // n_jobs`` threads)."""
    return {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}


def probe_threads(workers: int, env: dict[str, str]) -> str:
    """The thread pools a loky worker of ``workers`` (-1: one per core) reports in ``env``."""
    done = subprocess.run(
        [sys.executable, "-c", PROBE, str(workers)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    return done.stdout.strip() or done.stderr.strip().splitlines()[-1]


def sweep_once(
    workers: int, threads: int, runs: tuple[str, ...], sweep_dir: Path
) -> tuple[float, float]:
    """Wall seconds of the slice as one joblib sweep, and the runs' summed seconds."""
    command = [
        sys.executable,
        "-m",
        "shiv.app.main",
        "-m",
        *runs,
        "hydra/launcher=joblib",
        f"hydra.launcher.n_jobs={workers}",
        f"hydra.sweep.dir={sweep_dir}",
        "hydra.sweep.subdir=${hydra.job.num}",
        "progress=false",
    ]
    started = time.perf_counter()
    subprocess.run(command, env=worker_env(threads), check=True, capture_output=True, text=True)
    wall = time.perf_counter() - started
    return wall, float(run_rows(sweep_dir)["run_s"].sum())


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--settings",
        type=lambda s: [parse_setting(x) for x in s.split(",")],
        default=[(2, 1), (2, 2), (1, 2)],
        help="comma-separated WORKERSxTHREADS, the first the baseline (default 2x1,2x2,1x2)",
    )
    parser.add_argument("--rounds", type=int, default=1, help="sweeps per setting (default 1)")
    parser.add_argument(
        "--slice", nargs="+", default=list(DEFAULT_SLICE), help="the sweep's shiv-run overrides"
    )
    args = parser.parse_args(argv)
    print(f"cores: {os.cpu_count()}; slice: {' '.join(args.slice)}; rounds: {args.rounds}")
    print(f"  today (n_jobs=-1, no thread variable): {probe_threads(-1, default_env())}")
    for workers, threads in args.settings:
        pools = probe_threads(workers, worker_env(threads))
        print(f"  {workers}x{threads}: a worker's thread pools: {pools}")
    walls: dict[tuple[int, int], list[float]] = {s: [] for s in args.settings}
    cpus: dict[tuple[int, int], list[float]] = {s: [] for s in args.settings}
    with tempfile.TemporaryDirectory(prefix="workers_threads-") as tmp:
        for round_ in range(args.rounds):
            for workers, threads in args.settings:
                sweep_dir = Path(tmp) / f"{workers}x{threads}-{round_}"
                wall, cpu = sweep_once(workers, threads, tuple(args.slice), sweep_dir)
                walls[(workers, threads)].append(wall)
                cpus[(workers, threads)].append(cpu)
                print(f"  round {round_}: {workers}x{threads}: {wall:.1f} s wall, {cpu:.1f} s runs")
    base = statistics.median(walls[args.settings[0]])
    print(
        f"\n{'setting':>8} {'median s':>9} {'min s':>7} {'runs s':>7} "
        f"{'x baseline':>10}  (baseline {args.settings[0][0]}x{args.settings[0][1]})"
    )
    for setting in args.settings:
        median = statistics.median(walls[setting])
        print(
            f"{setting[0]}x{setting[1]:<6} {median:9.1f} {min(walls[setting]):7.1f} "
            f"{statistics.median(cpus[setting]):7.1f} {median / base:10.2f}"
        )


if __name__ == "__main__":
    main()
