"""``shiv-run``: the thin Hydra front end. Composes the config, validates it, calls :func:`run`."""

from __future__ import annotations

import logging
import os
import string
import sys
import tempfile
import traceback
import warnings
from importlib import resources
from pathlib import Path
from typing import Any

import hydra
import yaml
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from shiv.app.cli_errors import CONFIG_ERROR, explain
from shiv.app.config import METHOD_SCHEMAS, ConfigError, register_configs
from shiv.app.job_failures import SWEEP_FAILED, clear_failure, failed_lines, record_failure
from shiv.app.leftovers import note_output_folder, remove_hydra_leftovers, remove_new_folders
from shiv.app.memory import prefer_small_pages
from shiv.app.methods import register_resolvers
from shiv.app.user_configs import register_user_configs
from shiv.app.validation import validate

register_configs()
register_resolvers(METHOD_SCHEMAS)  # ${shiv_budget_methods:...} of conf/sweep/budget.yaml
# Our conf/hydra/launcher/ray.yaml extends the plugin's schema on purpose (local Ray by default).
warnings.filterwarnings(
    "ignore", message=r"(?s).*'hydra/launcher/ray' is validated against ConfigStore schema.*"
)


def ensure_writable(folder: Path) -> None:
    """Create ``folder`` if needed and write (and drop) a file in it: a folder the results
    cannot go to fails here, before any work, not when the results are written."""
    note_output_folder(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryFile(dir=folder):
        pass


def log_shiv_warnings() -> None:
    """Every :class:`shiv.ShivWarning` (a notice that changes a result, e.g. the matched
    random control asking fewer than it matches) becomes a WARNING line of the ``shiv``
    logger, in the run's log and on the console, each time it is raised (Python would print
    it to stderr once per place). Other warnings are shown as before."""
    from shiv.notices import LOGGER_NAME, ShivWarning

    shown = warnings.showwarning
    if getattr(shown, "shiv_logs", False):
        return

    def show(message: Any, category: Any, filename: str, lineno: int, *args: Any) -> None:
        if issubclass(category, ShivWarning):
            logging.getLogger(LOGGER_NAME).warning("%s", message)
        else:
            shown(message, category, filename, lineno, *args)

    show.shiv_logs = True  # type: ignore[attr-defined]
    warnings.showwarning = show
    warnings.filterwarnings("always", category=ShivWarning)


@hydra.main(config_path="pkg://shiv.conf", config_name="config", version_base="1.3")
def _hydra_main(cfg: DictConfig) -> float:
    log_shiv_warnings()
    try:
        validate(cfg)
    except ConfigError as err:
        print(f"shiv-run: invalid config: {err}", file=sys.stderr)
        remove_hydra_leftovers(Path(HydraConfig.get().runtime.output_dir))
        sys.exit(CONFIG_ERROR)
    hydra_cfg = HydraConfig.get()
    if hydra_cfg.mode != RunMode.MULTIRUN:
        return task(cfg)
    job_dir = hydra_cfg.runtime.output_dir
    clear_failure(job_dir)
    try:
        return task(cfg)
    except Exception as err:  # one job's failure is recorded; the sweep goes on
        overrides = list(hydra_cfg.overrides.task)
        if not record_failure(job_dir, overrides, err):
            raise  # unrecorded, the launching process would not know: Hydra's own way
        return float("nan")


def task(cfg: DictConfig) -> float:
    """The job: the run (or the query-selection experiment) ``cfg`` describes, into
    ``cfg.output_dir``; the final iteration's cost. A reproduction's workers call it with a
    config composed as this job's ``shiv-run -m`` would (``shiv.experiments.pipeline.worker``)."""
    ensure_writable(Path(cfg.output_dir))
    if cfg.experiment == "query_selection":
        from shiv.app.query_selection.experiment import run_query_selection

        run_query_selection(cfg)
        return float("nan")
    from shiv.app.run import run

    results = run(cfg)
    return float(results["cost"].iloc[-1])


#: The user-facing config groups and the options ``conf/config.yaml`` picks by default.
GROUP_DEFAULTS = {
    "domain": "needle",
    "policy": "kernel_ridge",
    "method": "shiv",
    "scale": "paper",
    "sweep": "none",
    "supervisor": "scripted",
}


def broken_group_file(argv: list[str]) -> str | None:
    """One line naming a chosen config-group file that is empty or not a YAML mapping.

    Hydra reports such a file with a long traceback through its own internals; checking the
    files the command line selects (or the defaults) first gives one line that names it.
    """
    chosen = {group: {option} for group, option in GROUP_DEFAULTS.items()}
    for arg in argv:
        key, sep, value = arg.lstrip("+").partition("=")
        if sep and key in chosen:
            chosen[key] = {v.strip() for v in value.split(",") if v.strip()}
    conf = resources.files("shiv.conf")
    for group, options in chosen.items():
        for option in sorted(options):
            path = conf.joinpath(group, f"{option}.yaml")
            if not path.is_file():
                continue  # Hydra names unknown options itself, with the list of choices
            try:
                content = yaml.safe_load(path.read_text())
            except yaml.YAMLError as err:
                where = getattr(err, "problem_mark", None)
                line = f" (line {where.line + 1})" if where is not None else ""
                problem = getattr(err, "problem", None) or "not valid YAML"
                return f"config file {path} is not valid YAML{line}: {problem}"
            if content is None and group == "sweep":
                continue  # sweep=none: an option that adds nothing
            if not isinstance(content, dict):
                kind = "empty" if content is None else "not a mapping of keys to values"
                return f"config file {path} ({group}={option}) is {kind}"
    return None


def skip_unused_group_listings() -> None:
    """Make ``--help`` list the config groups only where the help template names them.

    Hydra's ``get_help`` always computes ``$APP_CONFIG_GROUPS`` and ``$HYDRA_CONFIG_GROUPS``
    (122 look-ups here, each copying the whole config repository: 2.7-3.7 s of a 3.8 s
    ``shiv-run --help``), though our template (``hydra.help.template`` in conf/config.yaml)
    lists the groups itself and names neither; a template that names one (``--hydra-help``'s,
    or a user's) gets Hydra's own listing. The text printed is the same either way.
    """
    from hydra._internal.hydra import Hydra

    hydras = Hydra.get_help
    if getattr(hydras, "shiv_skips_listings", False):
        return

    def get_help(self: Any, help_cfg: Any, cfg: Any, args_parser: Any, resolve: bool) -> str:
        template = str(help_cfg.template)
        if "CONFIG_GROUPS" in template:
            return hydras(self, help_cfg, cfg, args_parser, resolve)
        return string.Template(template).substitute(
            FLAGS_HELP=self.format_args_help(args_parser),
            HYDRA_CONFIG_GROUPS="",
            APP_CONFIG_GROUPS="",
            CONFIG=OmegaConf.to_yaml(cfg, resolve=resolve),
        )

    get_help.shiv_skips_listings = True  # type: ignore[attr-defined]
    Hydra.get_help = get_help


def main() -> None:
    """Console-script entry point."""
    prefer_small_pages()
    if {"--help", "-h"} & set(sys.argv[1:]):
        skip_unused_group_listings()
    if (problem := register_user_configs(sys.argv[1:])) is not None:
        print(f"shiv-run: invalid config: {problem}", file=sys.stderr)
        sys.exit(CONFIG_ERROR)
    if (problem := broken_group_file(sys.argv[1:])) is not None:
        print(f"shiv-run: {problem}", file=sys.stderr)
        sys.exit(CONFIG_ERROR)
    try:
        _run_reporting_errors()
    except KeyboardInterrupt as stop:
        print(f"shiv-run: {interrupted_line(stop)}", file=sys.stderr)
        sys.exit(130)
    if lines := failed_lines():
        for line in lines:
            print(f"shiv-run: {line}", file=sys.stderr)
        sys.exit(SWEEP_FAILED)


def interrupted_line(stop: KeyboardInterrupt) -> str:
    """The one line Ctrl-C prints: what was kept and how to resume."""
    from shiv.app.run import RunInterrupted

    kept = f"{stop}; " if isinstance(stop, RunInterrupted) else "interrupted; "
    return kept + "run the same command again to resume"


def _run_reporting_errors() -> None:
    """Run Hydra's main; a user's config or folder error becomes one line and exit status
    ``CONFIG_ERROR`` (Hydra's own errors included), and removes the folders made for it.

    Hydra prints its errors itself, with a traceback and status 1, unless
    ``HYDRA_FULL_ERROR=1``: set here so that its errors reach :func:`explain`. A user who
    sets it gets every error as a full traceback, as Hydra documents.
    """
    users_setting = os.environ.get("HYDRA_FULL_ERROR")
    user_wants_tracebacks = users_setting == "1"
    os.environ["HYDRA_FULL_ERROR"] = "1"
    try:
        _hydra_main()
    except SystemExit as stop:
        if stop.code == CONFIG_ERROR:
            remove_new_folders()
        raise
    except Exception as err:
        line = None if user_wants_tracebacks else explain(err)
        if line is None:
            if user_wants_tracebacks:
                raise
            _print_task_traceback(err)
            sys.exit(1)
        print(f"shiv-run: {line}", file=sys.stderr)
        remove_new_folders()
        sys.exit(CONFIG_ERROR)
    finally:
        if users_setting is None:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        else:
            os.environ["HYDRA_FULL_ERROR"] = users_setting


def _print_task_traceback(err: BaseException) -> None:
    """A bug's traceback from the run's own frame down, as Hydra prints it (its frames
    above the run left out)."""
    task_code = _hydra_main.__wrapped__.__code__
    tb = err.__traceback__
    while tb is not None and tb.tb_frame.f_code is not task_code:
        tb = tb.tb_next
    traceback.print_exception(type(err), err, tb or err.__traceback__)
    print(
        "\nSet the environment variable HYDRA_FULL_ERROR=1 for a complete stack trace.",
        file=sys.stderr,
    )


if __name__ == "__main__":
    main()
