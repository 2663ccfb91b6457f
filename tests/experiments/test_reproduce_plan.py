"""The reproduction's plan: each sweep's jobs, its random control, the ablations and
their controls, each into its own directory; bad arguments fail with a message."""

from __future__ import annotations

import pytest

from shiv.experiments.pipeline.driver import main
from shiv.experiments.pipeline.jobs import GRID, build_graph
from shiv.experiments.pipeline.plan import QUICK_SEEDS, plan_all, plan_sweep
from shiv.experiments.registry import LEARNING_CURVES, NAMES
from shiv.experiments.report.ablations import (
    ABLATIONS,
    BY_NAME,
)

# --- planning -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "paper_runs", "quick_runs"),
    [
        ("fig3_driving", 80, 2 * QUICK_SEEDS),
        ("fig4_grasping", 16, 2 * QUICK_SEEDS),
        ("fig5_needle", 80, 2 * QUICK_SEEDS),
        ("fig6_query_selection", 50, QUICK_SEEDS),
        ("table1_sigma_sensitivity", 360, 9 * QUICK_SEEDS),
        ("sigma_procedure", 3, 3),  # one development trial per domain at every scale
    ],
)
def test_plans_count_the_jobs_of_each_sweep(tmp_path, name, paper_runs, quick_runs):
    paper = plan_sweep(name, "paper", tmp_path, None, [])
    quick = plan_sweep(name, "quick", tmp_path, None, [])
    assert (paper.n_runs, quick.n_runs) == (paper_runs, quick_runs)
    assert paper.sweep_dir == (tmp_path / "paper" / name).resolve()
    assert quick.sweep_dir == (tmp_path / "quick" / name).resolve()
    assert f"hydra.sweep.dir={quick.sweep_dir}" in quick.overrides
    assert "~hydra.callbacks.aggregate" in quick.overrides
    assert any(o.startswith("hydra.sweep.subdir=") and "seed${seed}" in o for o in quick.overrides)


def test_seed_override_keeps_the_sweeps_first_seed_and_gets_its_own_directory(tmp_path):
    plan = plan_sweep("fig6_query_selection", "quick", tmp_path, 2, ["a=b"])
    assert "hydra.sweeper.params.seed='range(1000,1002)'" in plan.overrides
    assert plan.sweep_dir.parent.name == "quick-2seeds"
    assert plan.n_runs == 2
    assert plan.overrides[-1] == "a=b"


def test_each_learning_curve_sweep_is_followed_by_its_matched_random_control(tmp_path):
    plans = plan_all(list(NAMES), "quick", tmp_path, None, [], ablations=False)
    names = [p.name for p in plans]
    assert names == [
        "fig3_driving",
        "fig3_driving+random",
        "fig4_grasping",
        "fig4_grasping+random",
        "fig5_needle",
        "fig5_needle+random",
        "fig6_query_selection",
        "table1_sigma_sensitivity",
        "sigma_procedure",
        "budget_driving",
        "budget_grasping",
        "budget_needle",
    ]
    for name in LEARNING_CURVES:
        main_plan, random = plans[names.index(name)], plans[names.index(f"{name}+random")]
        assert random.sweep_dir == main_plan.sweep_dir  # lands in random/seed<N> beside them
        assert random.kind == "random" and random.n_runs == QUICK_SEEDS
        assert "hydra.sweeper.params.method='random'" in random.overrides
        assert "method=random" in random.overrides
        assert f"method.match_dir={main_plan.sweep_dir / 'shiv'}" in random.overrides
        assert "hydra.sweeper.params.seed='range(0,3)'" in random.overrides
    graph = build_graph(plans, {})
    assert len(graph.jobs) == sum(p.n_runs for p in plans)
    for job in graph.jobs:  # a random control waits for its seed's SHIV run, nothing else
        if job.kind == "random":
            (before,) = job.after
            assert before == f"{job.artifact}:method=shiv,seed={job.params['seed']}"
        else:
            assert job.after == ()


def test_a_tuning_run_waits_for_its_grid_points_and_nothing_else(tmp_path):
    plans = plan_all(["sigma_procedure"], "quick", tmp_path, None, [], ablations=False)
    (plan,) = plans
    run_ids = [f"sigma_procedure:domain={d},seed=5000" for d in ("driving", "grasping", "needle")]
    graph = build_graph(plans, {run_ids[0]: [(1.0, 1.0), (2.0, 1.0)]})
    grid = [j for j in graph.jobs if j.kind == GRID]
    assert [j.point for j in grid] == [(1.0, 1.0), (2.0, 1.0)]
    by_id = graph.by_id
    assert set(by_id[run_ids[0]].after) == {j.id for j in grid}
    assert by_id[run_ids[1]].after == () and all(j.after == () for j in grid)


def test_ablations_run_into_their_own_directories_with_their_overrides(tmp_path):
    quick = plan_all(list(NAMES), "quick", tmp_path, None, [])
    ablations = [p for p in quick if p.kind == "ablation"]
    assert [p.name for p in ablations] == [f"ablation:{a.name}" for a in ABLATIONS]
    main_dirs = {p.sweep_dir for p in quick if p.kind == "main"}
    assert not main_dirs & {p.sweep_dir for p in ablations}
    for plan in ablations:
        ablation = BY_NAME[plan.name.removeprefix("ablation:")]
        assert plan.sweep_dir.parent.name == "ablations"
        assert all(o in plan.overrides for o in ablation.overrides)
        assert plan.artifact == ablation.artifact
    by_name = {p.name.removeprefix("ablation:"): p for p in ablations}
    assert "hydra.sweeper.params.method='dagger,shiv'" in (
        by_name["driving_heading_noise_3deg"].overrides
    )
    assert "hydra.sweeper.params.method='shiv'" in by_name["grasping_eps_code_a"].overrides
    table1 = by_name["table1_sigma_r_equals_sigma"]
    assert "method.sigma_r=${method.sigma}" in table1.overrides
    assert table1.n_runs == 9 * QUICK_SEEDS  # quick: the quick seeds, like everything else
    paper = plan_all(["table1_sigma_sensitivity"], "paper", tmp_path, None, [])
    (paper_table1,) = [p for p in paper if p.kind == "ablation"]
    assert paper_table1.n_runs == 9 * 10
    assert "hydra.sweeper.params.seed='range(0,10)'" in paper_table1.overrides
    assert paper_table1.sweep_dir.name == "table1_sigma_r_equals_sigma-10seeds"
    only_needle = plan_all(["fig5_needle"], "quick", tmp_path, None, [])
    assert {BY_NAME[p.ablation].artifact for p in only_needle[2:]} == {"fig5_needle"}


def test_each_ablation_of_a_learning_curve_is_followed_by_its_own_random_control(tmp_path):
    for scale in ("quick", "paper"):
        plans = plan_all(list(NAMES), scale, tmp_path, None, [])
        names = [p.name for p in plans]
        for ablation in ABLATIONS:
            stage = f"ablation:{ablation.name}"
            if ablation.artifact not in LEARNING_CURVES:
                assert f"{stage}+random" not in names  # Table I's row says why it has none
                continue
            own, control = plans[names.index(stage)], plans[names.index(stage) + 1]
            assert control.name == f"{stage}+random" and control.kind == "ablation_random"
            assert control.ablation == ablation.name and control.artifact == ablation.artifact
            assert control.sweep_dir == own.sweep_dir  # lands in random/seed<N> beside them
            assert control.n_runs * len(ablation.methods) == own.n_runs
            assert "method=random" in control.overrides
            assert f"method.match_dir={own.sweep_dir / 'shiv'}" in control.overrides
            seeds = [o for o in own.overrides if o.startswith("hydra.sweeper.params.seed=")]
            assert seeds == [
                o for o in control.overrides if o.startswith("hydra.sweeper.params.seed=")
            ]
            # the domain's overrides go with it, SHIV's own do not
            for override in ablation.overrides:
                assert (override in control.overrides) == (not override.startswith("method."))
    added = [
        p for p in plan_all(list(NAMES), "paper", tmp_path, None, []) if p.kind == "ablation_random"
    ]
    assert sum(p.n_runs for p in added) == 242  # the paper-scale cost of the controls


def test_bad_arguments_fail_with_a_message(capsys):
    assert main(["--scale", "quick", "--only", "fig9"]) == 2
    assert "fig9" in capsys.readouterr().err
    assert main(["--scale", "quick", "--seeds", "0"]) == 2
    with pytest.raises(SystemExit):
        main(["--scale", "huge"])
