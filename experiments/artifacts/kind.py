"""What an artifact kind does, as one strategy object (:class:`ArtifactKind`).

Each kind of the paper's artifacts (learning curves, Fig. 6's query selection, Table I's
sigma table) is a subclass in the module that draws it; :data:`shiv.experiments.artifacts.KINDS`
names them. Everything the reproduction does with an artifact goes through its kind: aggregate
its sweep into files, list its rows of ``summary.csv``, compute them, write its REPORT
section, and give its row of the ablation table. A new figure of an existing kind is a
registry entry plus a sweep YAML; a new kind is a subclass plus its entry in ``KINDS``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path

import pandas as pd

from shiv.experiments.registry import Artifact, Quantity


class ArtifactKind(ABC):
    """The strategy of one kind of artifact; stateless (one shared instance per kind)."""

    #: Whether the sweep is followed by SHIV's random control, a sweep of ``method=random``
    #: matched per iteration to the sweep's SHIV runs.
    random_control: bool = False

    def figure(self, entry: Artifact) -> str:
        """The file the REPORT section shows."""
        return f"{entry.name}.png"

    def report_figure(self, entry: Artifact, out_dir: Path) -> str:
        """The REPORT section's figure: a link to the image, or a note that it is missing."""
        figure = self.figure(entry)
        if (out_dir / figure).is_file():
            return f"![{entry.title}]({figure})"
        return "(figure not produced)"

    @abstractmethod
    def aggregate(
        self, entry: Artifact, results_dir: Path, out_dir: Path, skip_unfinished: bool
    ) -> pd.DataFrame:
        """Build the artifact's files in ``out_dir`` from the runs below ``results_dir``."""

    @abstractmethod
    def quantities(self, entry: Artifact) -> list[Quantity]:
        """The artifact's rows of ``summary.csv``, in order."""

    @abstractmethod
    def summary_rows(
        self, entry: Artifact, artifact_dir: Path | None, results: pd.DataFrame | None
    ) -> list[dict[str, object]]:
        """The values of :meth:`quantities` (NaN where not measured): from the artifact's
        files in ``artifact_dir`` (None: the sweep did not run) and its runs ``results``."""

    @abstractmethod
    def report_text(
        self,
        entry: Artifact,
        rows: pd.DataFrame,
        out_dir: Path,
        results: pd.DataFrame | None,
    ) -> str:
        """The REPORT section's sentences below its quantity table (the report adds what the
        ablation table says about the artifact after them)."""

    def report_closing(self, entry: Artifact, out_dir: Path) -> str:
        """What closes the REPORT section after the sentences and the ablation text, e.g. a
        second figure ('' if nothing)."""
        return ""

    @abstractmethod
    def ablation_numbers(self, frame: pd.DataFrame) -> dict[str, object]:
        """The numbers an ablation row reports for one variant's runs ``frame``."""

    @abstractmethod
    def ablation_cells(self, default: pd.Series, ablated: pd.Series) -> str:
        """The ablation table's last three cells (headline, final performance, labels) for
        the default's and the ablation's numbers, ``|``-separated and closed."""


class MarkdownTableKind(ArtifactKind):
    """A kind whose artifact is a Markdown table (``<name>.md``), shown inline in its REPORT
    section rather than linked as an image."""

    def figure(self, entry: Artifact) -> str:
        return f"{entry.name}.md"

    def report_figure(self, entry: Artifact, out_dir: Path) -> str:
        table = out_dir / self.figure(entry)
        return table.read_text().strip() if table.is_file() else "(table not produced)"
