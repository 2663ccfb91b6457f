"""The artifact registry drives the reproduction: its plan, its summary rows and their units,
and the sweeps composed through Hydra rather than read as text."""

from __future__ import annotations

import math
from importlib import resources

import pytest
import yaml

from shiv.experiments import registry
from shiv.experiments.artifacts import kind_of
from shiv.experiments.numbers import fmt, points
from shiv.experiments.pipeline.plan import QUICK_SEEDS, first_seeds, plan_all, plan_sweep
from shiv.experiments.registry import ARTIFACTS, BY_NAME, NAMES, compose_sweep, jobs
from shiv.experiments.report.summary import build_summary


def test_the_registry_drives_the_plan(tmp_path, monkeypatch):
    plans = plan_all(list(NAMES), "quick", tmp_path, None, [], ablations=False)
    expected = []
    for entry in ARTIFACTS:
        expected.append(entry.name)
        if kind_of(entry).random_control:
            expected.append(f"{entry.name}+random")
    assert [p.name for p in plans] == expected
    # An artifact added to the registry is planned, in the registry's order, with no other
    # list to update.
    extra = registry.Artifact(name="fig5_needle_again", kind="learning_curve", title="t", setup="s")
    monkeypatch.setitem(registry.BY_NAME, extra.name, extra)
    monkeypatch.setattr(registry, "compose_sweep", lambda name: compose_sweep("fig5_needle"))
    monkeypatch.setattr("shiv.experiments.pipeline.plan.compose_sweep", registry.compose_sweep)
    more = plan_all([extra.name], "quick", tmp_path, None, [], ablations=False)
    assert [p.name for p in more] == [extra.name, f"{extra.name}+random"]


def test_a_range_seed_sweep_composes_to_its_job_list(tmp_path):
    plan = plan_sweep("table1_sigma_sensitivity", "quick", tmp_path, 2, [])
    sigmas = ["1", "5", "10", "25", "50", "150", "200", "250", "350"]
    assert plan.jobs == [{"method.sigma": s, "seed": str(i)} for s in sigmas for i in (0, 1)]
    assert plan.n_runs == 18
    assert "hydra.sweeper.params.seed='range(0,2)'" in plan.overrides
    paper = plan_sweep("fig6_query_selection", "paper", tmp_path, None, [])
    assert paper.jobs == [{"seed": str(s)} for s in range(1000, 1050)]
    quick = plan_sweep("fig3_driving", "quick", tmp_path, None, [])
    assert quick.jobs == [
        {"method": m, "seed": str(s)} for m in ("dagger", "shiv") for s in range(QUICK_SEEDS)
    ]


def test_first_seeds_keeps_the_sweeps_start_or_lists_its_values():
    assert first_seeds("range(1000,1050)", 3) == "range(1000,1003)"
    assert first_seeds("4,8,15,16", 2) == "4,8"
    assert jobs({"a": "x,y", "b": "range(0,2)"}) == [
        {"a": "x", "b": "0"},
        {"a": "x", "b": "1"},
        {"a": "y", "b": "0"},
        {"a": "y", "b": "1"},
    ]


@pytest.mark.parametrize("name", NAMES)
def test_a_sweep_yaml_does_not_repeat_its_name_and_composes_to_it(name):
    text = resources.files("shiv.conf").joinpath("sweep", f"{name}.yaml").read_text()
    assert name not in yaml.dump(yaml.safe_load(text))  # comments aside
    from hydra import compose, initialize_config_module

    from shiv.app.config import register_configs

    register_configs()
    with initialize_config_module(config_module="shiv.conf", version_base=None):
        cfg = compose("config", overrides=[f"sweep={name}"], return_hydra_config=True)
    assert cfg.hydra.callbacks.aggregate.artifact == name
    assert cfg.hydra.sweep.dir.startswith(f"outputs/sweeps/{name}/")


def test_table1s_sweep_runs_the_papers_sigmas_and_the_small_ones():
    entry = BY_NAME["table1_sigma_sensitivity"]
    swept = [float(s) for s in registry.swept_values(entry.name, "method.sigma")]
    assert set(entry.paper_table) <= set(swept)  # every paper value is measured
    assert swept == sorted(swept) and {5.0, 10.0, 25.0} <= set(swept)


def test_fig6s_paper_ranking_follows_the_paper_miss_rates():
    entry = BY_NAME["fig6_query_selection"]
    paper_bars = ["confidence", "mmd", "qbc", "novelty", "shiv"]
    assert list(entry.selectors) == [*paper_bars, "ensemble", "safedagger", "knn"]  # the bars
    assert all(math.isnan(entry.selectors[s].paper_miss_rate) for s in list(entry.selectors)[5:])
    assert entry.paper_ranking() == ["shiv", "novelty", "qbc", "mmd", "confidence"]


def test_the_summary_carries_the_registrys_units_and_paper_values(tmp_path):
    summary = build_summary(tmp_path, {}, "quick")
    expected = [q for entry in ARTIFACTS for q in kind_of(entry).quantities(entry)]
    assert list(summary["quantity"]) == [q.name for q in expected]
    assert list(summary["unit"]) == [q.unit for q in expected]
    by_name = summary.set_index("quantity")
    assert by_name.loc["grasping_query_reduction", "unit"] == "fraction"
    assert by_name.loc["grasping_query_reduction", "paper"] == 0.64
    assert by_name.loc["fig6_beats_random_qbc", "unit"] == "percentage points"
    assert by_name.loc["table1_labels_sigma_200", ["unit", "paper"]].tolist() == [
        "states labelled",
        1524,
    ]


def test_the_report_prints_by_unit_not_by_name():
    assert fmt(0.713, "fraction") == "71.3 %"
    assert fmt(15.04, "percent") == "15.0 %"
    assert fmt(-3.25, "percentage points") == "-3.2 points"
    assert fmt(0.1234, "normalised performance difference") == "+0.123"
    assert fmt(1523.6, "states labelled") == "1524"
    assert fmt(0.956, "normalised performance") == "0.96"
    assert fmt(0.25, "bandwidth") == "0.25" and fmt(200.0, "bandwidth") == "200"
    assert fmt(float("nan"), "fraction") == "n/a"
    assert points(-0.05, "fraction") == "5.0 points"
    assert points(12.0, "states labelled") == "12 labels"


def test_a_sweep_composes_inside_the_reproductions_hydra_context():
    """The reproduction composes its jobs inside one ``initialize_config_module``, and its
    report (the claims' confirmation plan) may ask for a sweep it did not plan: composing it
    there must not try to initialise Hydra a second time."""
    from hydra import initialize_config_module

    name = "budget_driving_centre"
    compose_sweep.cache_clear()
    with initialize_config_module(config_module="shiv.conf", version_base="1.3"):
        spec = compose_sweep(name)
    compose_sweep.cache_clear()
    assert spec == compose_sweep(name)
    assert "method" in spec.params
