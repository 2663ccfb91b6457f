"""A run's fingerprint gives each number a constructor takes as a float one form:
``method.sigma=200`` is the domain's 200.0, so Table I's sigma 200 is one run wherever it is
asked for; an estimator's int and float stay apart."""

from __future__ import annotations

from shiv.app.run_identity import config_fingerprint, normal_numbers

DRIVING = ["domain=driving", "method=shiv", "seed=5001"]


def fingerprint(compose_cfg, overrides):
    return config_fingerprint(compose_cfg(overrides))


def test_sigma_200_and_200_0_are_one_fingerprint(compose_cfg):
    default = fingerprint(compose_cfg, DRIVING)
    assert fingerprint(compose_cfg, [*DRIVING, "method.sigma=200"]) == default
    assert fingerprint(compose_cfg, [*DRIVING, "method.sigma=200.0"]) == default
    assert fingerprint(compose_cfg, [*DRIVING, "method.sigma=200", "method.sigma_r=200"]) == default
    assert fingerprint(compose_cfg, [*DRIVING, "method.sigma=201"]) != default


def test_table1_at_200_and_its_sigma_r_equals_sigma_ablation_are_one_fingerprint(compose_cfg):
    table1 = ["sweep=table1_sigma_sensitivity", "method.sigma=200", "seed=3"]
    ablation = [*table1, "method.sigma_r=${method.sigma}"]
    assert fingerprint(compose_cfg, table1) == fingerprint(compose_cfg, ablation)
    other = ["sweep=table1_sigma_sensitivity", "method.sigma=150", "seed=3"]
    assert fingerprint(compose_cfg, other) != fingerprint(compose_cfg, [*other, ablation[-1]])


def test_a_float_parameter_of_the_environment_is_normalised_too(compose_cfg):
    noisy = fingerprint(compose_cfg, [*DRIVING, "domain.env.heading_noise_deg=3"])
    assert fingerprint(compose_cfg, [*DRIVING, "domain.env.heading_noise_deg=3.0"]) == noisy


def test_an_estimators_int_and_float_stay_apart(compose_cfg):
    # scikit-learn gives an int and a float different meanings in places (max_features=1 is
    # one feature, 1.0 all of them), and its constructors carry no annotations to say which.
    one = fingerprint(compose_cfg, [*DRIVING, "policy.estimator.C=1"])
    assert fingerprint(compose_cfg, [*DRIVING, "policy.estimator.C=1.0"]) != one


def test_normal_numbers_touch_only_float_parameters_of_constructor_nodes():
    resolved = {
        "method": {"_target_": "shiv.selectors.SHIV", "sigma": 200, "eps": 0, "nu": 0.1},
        "policy": {"estimator": {"_target_": "sklearn.svm.LinearSVC", "C": 1}},
        "seed": 3,
    }
    out = normal_numbers(resolved)
    assert type(out["method"]["sigma"]) is float and out["method"]["sigma"] == 200.0
    assert type(out["method"]["eps"]) is float
    assert type(out["policy"]["estimator"]["C"]) is int
    assert type(out["seed"]) is int
    assert normal_numbers({"method": {"_target_": "no.such.Class", "sigma": 2}}) == {
        "method": {"_target_": "no.such.Class", "sigma": 2}
    }
