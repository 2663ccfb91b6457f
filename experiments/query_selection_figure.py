"""Fig. 6: truly risky states each selector calls safe, and the share of states it flags."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from shiv.experiments.io import load_results  # noqa: E402
from shiv.experiments.reference import paper_values  # noqa: E402

from shiv.results import save_figure_atomic, write_csv_atomic  # noqa: E402

#: The paper's order of the bars (Fig. 6) and how each selector is labelled.
ORDER = ["confidence", "mmd", "qbc", "novelty", "shiv"]
LABELS = {
    "confidence": "Confidence",
    "mmd": "MMD",
    "qbc": "Query by committee",
    "novelty": "One-class SVM",
    "shiv": "SHIV",
}


def summarise(frame: pd.DataFrame) -> pd.DataFrame:
    """Per selector: mean and standard error over trials of miss rate and query rate (%)."""
    paper = paper_values()
    rows = []
    for name, cell in frame.groupby("selector"):
        n = len(cell)
        miss = cell["miss_rate"].dropna()
        rows.append(
            {
                "selector": name,
                "n_trials": n,
                "miss_rate_mean": miss.mean(),
                "miss_rate_se": miss.std(ddof=1) / np.sqrt(len(miss)) if len(miss) > 1 else 0.0,
                "query_rate_mean": cell["query_rate"].mean(),
                "query_rate_se": cell["query_rate"].std(ddof=1) / np.sqrt(n) if n > 1 else 0.0,
                "truly_risky_share_mean": (100 * cell["n_truly_risky"] / cell["n_states"]).mean(),
                "paper_miss_rate": paper["fig6_miss_rate_percent"].get(name, np.nan),
                "paper_miss_rate_se": paper["fig6_miss_rate_se_percent"].get(name, np.nan),
            }
        )
    summary = pd.DataFrame(rows)
    rank = {name: i for i, name in enumerate(ORDER)}
    return summary.sort_values("selector", key=lambda s: s.map(rank)).reset_index(drop=True)


def plot_query_selection(csv_path: Path, png_path: Path) -> Path:
    """Two bar charts with standard errors, drawn from the summary CSV."""
    summary = pd.read_csv(csv_path)
    labels = [LABELS.get(s, s) for s in summary["selector"]]
    x = np.arange(len(summary))
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    left.bar(x - 0.2, summary["miss_rate_mean"], 0.4, yerr=summary["miss_rate_se"], label="ours")
    left.bar(
        x + 0.2,
        summary["paper_miss_rate"],
        0.4,
        yerr=summary["paper_miss_rate_se"],
        color="0.7",
        label="paper",
    )
    left.set_ylabel("% of truly risky states called safe")
    left.set_title(f"Fig. 6: missed risky states ({int(summary['n_trials'].max())} tracks)")
    left.legend()
    right.bar(x, summary["query_rate_mean"], 0.5, yerr=summary["query_rate_se"], color="#e6750a")
    right.set_ylabel("% of roll-out states flagged risky")
    right.set_title("query rate (flagging everything misses nothing)")
    for ax in (left, right):
        ax.set_xticks(x, labels, rotation=20, ha="right")
        ax.grid(axis="y", alpha=0.3)
    return save_figure_atomic(fig, png_path)


def make_query_selection(results_root: str | Path, out_dir: str | Path) -> pd.DataFrame:
    """Aggregate the Fig. 6 sweep into ``fig6_query_selection.{csv,png}``."""
    out = Path(out_dir)
    summary = summarise(load_results(results_root))
    csv_path = write_csv_atomic(summary, out / "fig6_query_selection.csv")
    plot_query_selection(csv_path, out / "fig6_query_selection.png")
    return summary
