"""What a user's mistakes give: one line, exit 2, before any work, and no folder left behind."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import pytest

from shiv.app.cli_errors import CONFIG_ERROR, explain
from shiv.app.config import ConfigError
from shiv.app.leftovers import (
    note_new_folder,
    outermost_missing,
    remove_hydra_leftovers,
    remove_new_folders,
)
from shiv.app.results import run_figure
from shiv.app.validation import validate


def every_entry(root: Path) -> list[Path]:
    return sorted(root.rglob("*"))


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["domain=needle", "policy=linear_svm"], ["continuous", "regressor", "kernel_ridge"]),
        (["domain=driving", "policy=kernel_ridge"], ["discrete", "linear_svm"]),
        (
            ["domain=needle", "method=random", "method.match_dir=/nonexistent"],
            ["method.match_dir='/nonexistent'", "/nonexistent/seed0"],
        ),
        (["domain=needle", "method.sigm=4"], ["method.sigm is not a key of method", "sigma"]),
        (["domain=nope"], ["domain=nope", "needle"]),
        (["-m", "domain=needle", "method=dagger,shiv", "method.sigm=4"], ["method.sigm"]),
    ],
)
def test_a_refused_command_is_one_line_exit_2_and_leaves_no_folder(
    shiv_run, tmp_path, args, expected
):
    proc = shiv_run(*args, "scale=quick")
    message = proc.stderr + proc.stdout
    assert proc.returncode == CONFIG_ERROR, message
    assert "Traceback" not in message
    assert "+method.sigm" not in message  # Hydra's advice, which would add the typo
    assert len(message.strip().splitlines()) <= 5, message
    for part in expected:
        assert part in message
    assert every_entry(tmp_path) == [], "a refused run left a folder behind"


def test_an_unwritable_output_folder_is_one_line_naming_it(shiv_run, tmp_path):
    if os.geteuid() != 0:
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o555)
        folder = locked
    elif _refuses("/sys"):
        folder = Path("/sys")  # root writes anywhere but to a kernel file system
    else:
        pytest.skip("no folder this user cannot write")
    proc = shiv_run("domain=needle", "scale=quick", f"hydra.run.dir={folder}/run")
    message = proc.stderr + proc.stdout
    assert proc.returncode == CONFIG_ERROR, message
    assert "Traceback" not in message
    assert len(message.strip().splitlines()) <= 5, message
    assert f"cannot write to the folder {folder}" in message
    assert not (folder / "run").exists()


def _refuses(folder: str) -> bool:
    try:
        os.mkdir(Path(folder) / "shiv-write-probe")
    except OSError:
        return True
    os.rmdir(Path(folder) / "shiv-write-probe")
    return False


@pytest.mark.parametrize(
    ("multirun", "where", "reason"),
    [
        (False, "/proc/x", "/proc is on the kernel's proc file system"),
        (True, "/proc/x", "/proc is on the kernel's proc file system"),
        (False, "{tmp}/a_file/run", "{tmp}/a_file is a file, not a folder"),
        (True, "{tmp}/a_file", "{tmp}/a_file exists and is not a folder"),
    ],
    ids=["proc", "proc_sweep", "file_in_path", "sweep_dir_is_a_file"],
)
def test_an_output_folder_that_cannot_be_made_is_one_line_naming_it_and_why(
    shiv_run, tmp_path, where, reason, multirun
):
    if where.startswith("/proc") and not Path("/proc/self").is_dir():
        pytest.skip("no /proc here")
    (tmp_path / "a_file").write_text("in the way")
    folder = where.format(tmp=tmp_path)
    if multirun:
        proc = shiv_run("-m", f"hydra.sweep.dir={folder}", "scale=quick", "seed=0,1")
    else:
        proc = shiv_run(f"hydra.run.dir={folder}", "scale=quick")
    message = proc.stderr + proc.stdout
    assert proc.returncode == CONFIG_ERROR, message
    assert "Traceback" not in message
    assert len(message.strip().splitlines()) <= 5, message
    assert f"cannot make the folder {folder}: {reason.format(tmp=tmp_path)}" in message
    assert (tmp_path / "a_file").read_text() == "in the way"


def test_a_full_disk_under_an_output_folder_is_one_line_and_a_bug_elsewhere_keeps_its_trace(
    tmp_path, monkeypatch
):
    import errno

    from shiv.app import leftovers

    monkeypatch.setattr(leftovers, "output_folders", [tmp_path / "run"])
    monkeypatch.setattr("shiv.app.cli_errors.output_folders", leftovers.output_folders)
    full = OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "run" / "x.csv"))
    line = explain(full)
    assert line.startswith(f"cannot write to the folder {tmp_path / 'run'}: no space is left")
    elsewhere = FileNotFoundError(errno.ENOENT, "No such file", "/data/missing.npz")
    assert explain(elsewhere) is None


def test_an_existing_read_only_output_dir_fails_before_any_work(tmp_path):
    from shiv.app.main import ensure_writable

    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders")
    folder = tmp_path / "done"
    folder.mkdir()
    folder.chmod(0o555)
    with pytest.raises(PermissionError) as caught:
        ensure_writable(folder)
    assert f"cannot write to the folder {folder}" in explain(caught.value)


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (
            ["method.sigm=4"],
            "method.sigm is not a key of method (shiv) (did you mean method.sigma?); its keys "
            "are budget, carve_out",
        ),
        (
            ["domain.env.horizn=5"],
            "domain.env.horizn is not a key of domain.env (needle) (did you mean "
            "domain.env.horizon?)",
        ),
        (["policy.estimator.alpha=2"], "KernelRidge takes it: add it with +policy.estimator.alpha"),
        (["sed=3"], "sed is not a key of the config (did you mean seed?); its keys are audit"),
        (["metod=shiv"], "metod is not a key of the config (did you mean method?)"),
        (["method=nope"], "method=nope is not an option of method; its options are confidence"),
        (["domain=drving"], "domain=drving is not an option of domain (did you mean driving?)"),
        (["scale=qiuck"], "(did you mean quick?)"),
        (["method.nu=abc"], "method.nu=abc is not allowed: Value 'abc'"),
        (["seed=abc"], "seed=abc is not allowed: Value 'abc' of type 'str' could not be"),
        (["method.sigma=["], "cannot read the override 'method.sigma=['"),
    ],
)
def test_hydra_composition_errors_are_explained_in_one_line(compose_cfg, overrides, expected):
    with pytest.raises(Exception) as caught:
        compose_cfg(overrides)
    line = explain(caught.value)
    assert line is not None and "\n" not in line
    assert expected in line
    assert "To append" not in line


def test_a_bug_is_not_mistaken_for_a_config_error():
    assert explain(ZeroDivisionError("division by zero")) is None
    assert explain(FileNotFoundError(2, "No such file", "/data/x.csv")) is None


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (["domain=needle", "policy=linear_svm"], "the policies that fit: kernel_ridge"),
        (["domain=grasping", "policy=gram_linear_svm"], "continuous controls"),
        (["domain=driving", "policy=kernel_ridge"], "gram_linear_svm, linear_svm"),
    ],
)
def test_a_policy_of_the_wrong_kind_for_the_controls_is_refused(compose_cfg, overrides, expected):
    with pytest.raises(ConfigError, match="policy=") as caught:
        validate(compose_cfg(overrides))
    assert expected in str(caught.value)


@pytest.mark.parametrize("domain", ["needle", "driving", "grasping"])
def test_each_domain_accepts_its_default_policy(compose_cfg, domain):
    validate(compose_cfg([f"domain={domain}"]))


def test_a_counts_list_shorter_than_the_iterations_is_refused(compose_cfg):
    base = ["domain=needle", "method=random", "iterations=3"]
    with pytest.raises(ConfigError, match=r"method.counts=\[5, 5\] is not allowed: one count"):
        validate(compose_cfg([*base, "method.counts=[5,5]"]))
    validate(compose_cfg([*base, "method.counts=[5,5,5]"]))
    validate(compose_cfg([*base, "method.counts=[5,5,5,5]"]))


def test_match_dir_is_checked_before_the_run(compose_cfg, tmp_path):
    overrides = ["domain=needle", "method=random", f"method.match_dir={tmp_path}"]
    with pytest.raises(ConfigError, match="has no results.csv"):
        validate(compose_cfg(overrides))


def test_only_folders_holding_hydras_files_alone_are_removed(tmp_path):
    sweep = tmp_path / "sweep"
    refused = sweep / "shiv" / "seed1"
    finished = sweep / "shiv" / "seed0"
    for run in (refused, finished):
        (run / ".hydra").mkdir(parents=True)
        (run / ".hydra" / "config.yaml").write_text("seed: 0\n")
        (run / "shiv-run.log").write_text("")
    (finished / "results.csv").write_text("iteration\n0\n")
    (sweep / "multirun.yaml").write_text("")
    assert not remove_hydra_leftovers(sweep)
    assert not refused.exists()
    assert (finished / "results.csv").is_file() and (finished / ".hydra").is_dir()
    (finished / "results.csv").unlink()
    assert remove_hydra_leftovers(sweep)
    assert not sweep.exists()


def test_a_folder_that_existed_before_the_run_is_kept(tmp_path):
    existing = tmp_path / "outputs" / "runs"
    existing.mkdir(parents=True)
    run_dir = existing / "needle" / "shiv" / "t_seed0"
    assert outermost_missing(run_dir) == existing / "needle"
    note_new_folder(run_dir)
    (run_dir / ".hydra").mkdir(parents=True)
    remove_new_folders()
    assert existing.is_dir() and not (existing / "needle").exists()


def _results(**extra):
    return pd.DataFrame(
        {
            "states_labeled": [0, 10],
            "cost": [3.0, 1.0],
            "supervisor_cost": [0.5, 0.5],
            "method": "shiv",
            "domain": "toy",
            "seed": 0,
            **extra,
        }
    )


class UnitEnv:
    """An env class as results.csv names it, with the unit of its cost."""

    cost_unit = "cm"


def test_the_run_figure_names_the_cost_unit_and_that_lower_is_better():
    label = run_figure(_results(**{"domain.env._target_": "test_user_errors.UnitEnv"}))
    assert "[cm]" in label.axes[0].get_ylabel()
    assert "lower is better" in label.axes[0].get_ylabel()
    unnamed = run_figure(_results(**{"domain.env._target_": "no.such.Env"})).axes[0]
    assert "lower is better" in unnamed.get_ylabel() and "[" not in unnamed.get_ylabel()


def test_the_run_figure_plots_the_evaluation_cost_where_measured():
    frame = _results(eval_cost=[2.0, 0.25], supervisor_eval_cost=[0.1, 0.1])
    ax = run_figure(frame).axes[0]
    assert list(ax.lines[0].get_ydata()) == [2.0, 0.25]
    assert "evaluation" in ax.get_ylabel()


def test_the_needle_3d_panel_has_few_enough_ticks_not_to_overlap():
    """The 3-D axes are short in the drawing: at most four labels each (the default gave
    seven to nine on a 3 cm path, printed over each other)."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from shiv.domains.needle.render import tip_path_figure

    t = np.linspace(0.0, 1.0, 121)[:, None]
    start, goal = np.array([2.2, -1.8, 1.4]), np.array([1.0, 0.5, -0.5])
    fig = tip_path_figure(start * (1 - t) + goal * t, goal)
    FigureCanvasAgg(fig).draw()
    ax3 = fig.axes[0]
    for axis, limits in zip(
        (ax3.xaxis, ax3.yaxis, ax3.zaxis),
        (ax3.get_xlim(), ax3.get_ylim(), ax3.get_zlim()),
        strict=True,
    ):
        shown = [v for v in axis.get_majorticklocs() if min(limits) <= v <= max(limits)]
        assert 2 <= len(shown) <= 4, f"{axis.axis_name}: {shown}"


def test_reused_results_are_read_back_bit_for_bit(tmp_path):
    import warnings

    import numpy as np

    from shiv.app.run_identity import EXACT_FLOATS

    values = np.random.default_rng(5000).standard_normal(2000) * 10.0 ** np.arange(-10, 10).repeat(
        100
    )
    pd.DataFrame({"cost": values}).to_csv(tmp_path / "r.csv", index=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        back = pd.read_csv(tmp_path / "r.csv", **EXACT_FLOATS)
    assert (back["cost"].to_numpy() == values).all()


def test_config_error_is_the_one_status_for_a_refused_config():
    assert CONFIG_ERROR == 2
    assert (
        explain(ConfigError("seed=-1 is not allowed")) == "invalid config: seed=-1 is not allowed"
    )


def test_an_env_class_that_cannot_be_imported_is_refused_before_the_run(compose_cfg):
    with pytest.raises(ConfigError, match=r"domain.env._target_='no.Such' is not allowed"):
        validate(compose_cfg(["domain.env._target_=no.Such"]))
