"""domain.kernel's approximate-path keys reach the config and are validated."""

from __future__ import annotations

import pytest

from shiv.app.config import ConfigError
from shiv.app.validation import validate


def test_kernel_config_approx_is_validated(compose_cfg):
    cfg = compose_cfg(["domain=driving", "domain.kernel.approx=nystroem"])
    validate(cfg)
    assert cfg.domain.kernel.n_components == 500
    for override, key in (
        ("domain.kernel.approx=exactish", "domain.kernel.approx"),
        ("domain.kernel.n_components=0", "domain.kernel.n_components"),
    ):
        with pytest.raises(ConfigError, match=key):
            validate(compose_cfg(["domain=driving", override]))
