"""``shiv.experiments.compare``: two reproductions agree when only times and the code hash
differ, and disagree on any changed value or missing file."""

from __future__ import annotations

import pandas as pd

from shiv.experiments.compare import compare, main


def write_run(root, cost, seconds, code_hash="abc"):
    run = root / "sweeps" / "seed0"
    run.mkdir(parents=True)
    frame = pd.DataFrame(
        {"iteration": [0, 1], "cost": cost, "time_rollout_s": seconds, "config_hash": code_hash}
    )
    frame.to_csv(run / "results.csv", index=False)
    (run / "manifest.json").write_text(f'{{"sha": "{seconds[0]}"}}')
    (run / "shiv-run.log").write_text(f"took {seconds}")
    (root / "REPORT.md").write_text("# report\n")


def test_times_code_hash_manifests_and_logs_do_not_count(tmp_path):
    write_run(tmp_path / "a", cost=[3.0, 1.0], seconds=[0.5, 0.7], code_hash="abc")
    write_run(tmp_path / "b", cost=[3.0, 1.0], seconds=[0.9, 0.1], code_hash="def")
    for marker in (".reused", ".adopted"):  # a run reused or adopted: how, not what
        (tmp_path / "b" / "sweeps" / "seed0" / marker).write_text("def\n")
    result = compare(tmp_path / "a", tmp_path / "b")
    assert result.agree
    assert [p.name for p in result.same_but_times] == ["results.csv"]
    assert [p.name for p in result.identical] == ["REPORT.md"]
    assert main([str(tmp_path / "a"), str(tmp_path / "b")]) == 0


def test_a_changed_value_or_a_missing_file_disagrees(tmp_path, capsys):
    write_run(tmp_path / "a", cost=[3.0, 1.0], seconds=[0.5, 0.7])
    write_run(tmp_path / "b", cost=[3.0, 2.0], seconds=[0.5, 0.7])
    (tmp_path / "a" / "extra.csv").write_text("x\n1\n")
    result = compare(tmp_path / "a", tmp_path / "b")
    assert not result.agree
    assert [p.name for p in result.different] == ["results.csv"]
    assert [p.name for p in result.only_a] == ["extra.csv"]
    assert main([str(tmp_path / "a"), str(tmp_path / "b")]) == 1
    assert "differs: sweeps/seed0/results.csv" in capsys.readouterr().out


def test_a_missing_directory_is_one_line(tmp_path, capsys):
    assert main([str(tmp_path / "nope"), str(tmp_path)]) == 2
    assert "is not a directory" in capsys.readouterr().err


def test_an_ignored_column_may_exist_on_one_side_only(tmp_path):
    write_run(tmp_path / "a", cost=[3.0, 1.0], seconds=[0.5, 0.7])
    write_run(tmp_path / "b", cost=[3.0, 1.0], seconds=[0.5, 0.7])
    csv = tmp_path / "b" / "sweeps" / "seed0" / "results.csv"
    pd.read_csv(csv).assign(new_parameter=5).to_csv(csv, index=False)
    assert not compare(tmp_path / "a", tmp_path / "b").agree
    assert compare(tmp_path / "a", tmp_path / "b", ("new_parameter",)).agree
    assert main([str(tmp_path / "a"), str(tmp_path / "b"), "--ignore-column", "new_parameter"]) == 0


def test_an_int_and_a_float_of_the_same_number_agree_and_other_numbers_do_not(tmp_path):
    write_run(tmp_path / "a", cost=[3.0, 1.0], seconds=[0.5, 0.7])
    write_run(tmp_path / "b", cost=[3.0, 1.0], seconds=[0.5, 0.7])
    write_run(tmp_path / "c", cost=[3.0, 1.0], seconds=[0.5, 0.7])
    for root, sigma in (("a", [200, 200]), ("b", [200.0, 200.0]), ("c", [200.0, 200.5])):
        csv = tmp_path / root / "sweeps" / "seed0" / "results.csv"
        pd.read_csv(csv).assign(**{"method.sigma": sigma}).to_csv(csv, index=False)
    assert compare(tmp_path / "a", tmp_path / "b").agree
    assert not compare(tmp_path / "a", tmp_path / "c").agree
