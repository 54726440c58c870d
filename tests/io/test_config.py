import pytest

from base_placement.core.errors import FileFormatError, InvalidParameterError
from base_placement.io.config import params_with_overrides


def test_config_then_flags(tmp_path):
    (tmp_path / "p.yaml").write_text("d_min: 0.4\nd_max: 0.9\nk_obs: 3\n")
    p = params_with_overrides(tmp_path / "p.yaml", {"k_obs": 7, "d_max": None})
    assert (p.d_min, p.d_max, p.k_obs) == (0.4, 0.9, 7)


def test_bad_configs(tmp_path):
    (tmp_path / "p.yaml").write_text("d_min: 0.9\nd_max: 0.4\n")
    with pytest.raises(InvalidParameterError, match="d_min"):
        params_with_overrides(tmp_path / "p.yaml", {})
    (tmp_path / "q.yaml").write_text("robot_radius: [1, 2]\n")
    with pytest.raises(InvalidParameterError, match="robot_radius must be a number"):
        params_with_overrides(tmp_path / "q.yaml", {})
    (tmp_path / "r.yaml").write_text("- a\n")
    with pytest.raises(FileFormatError, match="mapping"):
        params_with_overrides(tmp_path / "r.yaml", {})
    with pytest.raises(FileFormatError, match="not found"):
        params_with_overrides(tmp_path / "absent.yaml", {})
