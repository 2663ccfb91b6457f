"""``shiv-run``: the thin Hydra front end. Composes the config, validates it, calls :func:`run`."""

from __future__ import annotations

import shutil
import sys
import warnings
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from shiv.config import ConfigError, register_configs, validate

register_configs()
# Our conf/hydra/launcher/ray.yaml extends the plugin's schema on purpose (local Ray by default).
warnings.filterwarnings(
    "ignore", message=r"(?s).*'hydra/launcher/ray' is validated against ConfigStore schema.*"
)


def _remove_empty_run_dir(run_dir: Path) -> None:
    """Remove the directory Hydra made for a run that never started (only its own files)."""
    if not run_dir.is_dir():
        return
    if all(p.name == ".hydra" or p.suffix == ".log" for p in run_dir.iterdir()):
        shutil.rmtree(run_dir)


@hydra.main(config_path="pkg://shiv.conf", config_name="config", version_base="1.3")
def _hydra_main(cfg: DictConfig) -> float:
    try:
        validate(cfg)
    except ConfigError as err:
        print(f"shiv-run: invalid config: {err}", file=sys.stderr)
        _remove_empty_run_dir(Path(HydraConfig.get().runtime.output_dir))
        sys.exit(2)
    if cfg.experiment == "query_selection":
        from shiv.query_selection import run_query_selection

        run_query_selection(cfg)
        return float("nan")
    from shiv.run import run

    results = run(cfg)
    return float(results["cost"].iloc[-1])


def main() -> None:
    """Console-script entry point."""
    _hydra_main()


if __name__ == "__main__":
    main()
