"""The node's private parameters: one per PlannerParams field, ~config, node settings."""

import pytest

from base_placement.core.errors import BasePlacementError
from base_placement.core.params import PlannerParams
from base_placement.ros.node_core import parameters
from base_placement.ros.ros1.node import NodeSettings, read_parameters


class FakeRospy:
    """get_param/has_param over a dict of private parameters (``~name``)."""

    def __init__(self, **private):
        self.values = {"~" + k: v for k, v in private.items()}

    def has_param(self, name):
        return name in self.values

    def get_param(self, name, default=None):
        return self.values.get(name, default)


def test_every_planner_field_is_a_private_parameter():
    values = {"robot_radius": 0.25, "footprint_padding": 0.01, "robot_height": 1.2, "d_min": 0.55,
              "d_max": 0.8, "k_obs": 3,
              "angle_step": 0.3, "floor_clearance": 0.04, "surface_clearance": 0.03,
              "unknown_is_free": True, "distance_step": 0.1, "own_margin": 0.02,
              "strategy": "reach", "reach_step": 0.03, "reach_keep": 2,
              "reach_refine_step": 0.1, "reach_fine_step": 0.05, "reach_sure_margin": 0.01, "stow_margin": 0.03, "footprint": "[]",
              "arm_direction": 0.0, "map_kind": "costmap",
              "drive": "differential"}
    # the test covers every field but the robot profile's own (the body's tiers)
    assert set(values) == set(PlannerParams().as_dict()) - set(parameters.PROFILE_PLANNER_PARAMS)
    params, settings = read_parameters(FakeRospy(**values))
    assert params == PlannerParams(**{**values, "footprint": None}) and settings == NodeSettings()


def test_robot_profile_gives_the_defaults_and_nav2_footprints_override_it(tmp_path):
    import math

    params, settings = read_parameters(FakeRospy(robot="stretch3"))
    assert settings.robot == "stretch3" and params.arm_direction == -math.pi / 2
    assert params.footprint == ((0.07, 0.171), (0.07, -0.195), (-0.276, -0.195), (-0.276, 0.171))
    params, _ = read_parameters(FakeRospy(robot="stretch3", footprint="[[0.1, 0.2], [0.1, -0.2], [-0.3, -0.2], [-0.3, 0.2]]",
                                          footprint_padding=0.05))
    assert params.footprint[0] == (0.1, 0.2) and params.footprint_padding == 0.05
    with pytest.raises(BasePlacementError, match="three points"):
        read_parameters(FakeRospy(footprint="[[0.1, 0.2]]"))
    (tmp_path / "bad.yaml").write_text("name: x\n")
    with pytest.raises(BasePlacementError, match="missing field") as info:
        read_parameters(FakeRospy(robot=str(tmp_path / "bad.yaml")))
    assert "\n" not in str(info.value)


def test_config_file_then_single_parameters(tmp_path):
    (tmp_path / "p.yaml").write_text("d_max: 0.9\nk_obs: 4\n")
    params, _ = read_parameters(FakeRospy(config=str(tmp_path / "p.yaml"), k_obs=7))
    assert (params.d_max, params.k_obs) == (0.9, 7)


def test_node_settings_and_bad_values():
    _, settings = read_parameters(FakeRospy(base_frame="base_footprint", tf_timeout=1.0,
                                            retry_pickup_reasons=["unreachable"]))
    assert settings.base_frame == "base_footprint" and settings.retry_pickup_reasons == ("unreachable",)
    with pytest.raises(BasePlacementError, match="~tf_timeout"):
        read_parameters(FakeRospy(tf_timeout=-1))
    with pytest.raises(BasePlacementError, match="k_obs"):
        read_parameters(FakeRospy(k_obs=-2))


def test_a_nav2_params_file_gives_the_footprint(tmp_path):
    (tmp_path / "nav2.yaml").write_text(
        "global_costmap:\n  global_costmap:\n    ros__parameters:\n"
        "      footprint: \"[[0.2, 0.15], [0.2, -0.15], [-0.2, -0.15], [-0.2, 0.15]]\"\n"
        "      footprint_padding: 0.04\n")
    params, _ = read_parameters(FakeRospy(nav2_params_file=str(tmp_path / "nav2.yaml"), footprint_padding=0.01))
    assert params.footprint == ((0.2, 0.15), (0.2, -0.15), (-0.2, -0.15), (-0.2, 0.15))
    assert params.footprint_padding == 0.04  # the file wins over the single parameter
    with pytest.raises(BasePlacementError, match="Nav2 params file not found"):
        read_parameters(FakeRospy(nav2_params_file=str(tmp_path / "absent.yaml")))
