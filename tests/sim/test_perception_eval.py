"""`eval perception`: the summary document and the CLI's errors."""

from base_placement.cli.main import main
from base_placement.sim.perception_eval import PerceptionEval, run_perception_eval


def test_summary_document():
    result = run_perception_eval(cells=[(2, 1)], kinds=("can",), clutter=(2,), first_seed=3)
    doc = result.as_dict()
    assert doc["frames"] == 1 and doc["depth_noise"] == "structured-light"
    assert set(doc["kinds"]) == {"can", "clutter"}
    can = doc["kinds"]["can"]
    assert can["objects"] == 1 and can["found"] == 1
    assert set(can["horizontal"]) == {"median", "max", "bias"}
    assert doc["phantoms"] == 0 and doc["meets_limits"] in (True, False)


def test_bad_flags_exit_2(capsys):
    assert main(["eval", "perception", "--depth-noise", "kinect9"]) == 2
    assert "--depth-noise" in capsys.readouterr().err
    assert main(["eval", "perception", "--clutter", "-1"]) == 2


def test_visibility_rule():
    import numpy as np

    from base_placement.sim.perception_eval import MIN_VISIBLE_PX, MIN_VISIBLE_WIDTH_PX, TruthObject

    def obj(pixels, width, occluded=True):
        return TruthObject("o", "clutter", "clutter", np.zeros(3), 0.05, 0.1, pixels, False, width, occluded)

    assert obj(MIN_VISIBLE_PX, MIN_VISIBLE_WIDTH_PX).required
    assert not obj(MIN_VISIBLE_PX - 1, 40).required  # hidden
    assert not obj(200, MIN_VISIBLE_WIDTH_PX - 1).required  # a strip beside a nearer object: mixed pixels
    assert obj(200, MIN_VISIBLE_WIDTH_PX - 1, occluded=False).required  # a thin thing standing free


def test_a_strip_of_an_object_is_not_required_but_reported():
    # the scene where it happens: a 6 cm box 2.45 m away behind a nearer one, seen as a strip 4 px
    # wide (64 pixels, 38 with depth) between that box and the room 3 m behind it
    from base_placement.sim.perception_eval import evaluate_scene

    result = evaluate_scene((2, 1), "cylinder", 4, 33)
    assert result.narrow == ("clutter_2",)
    assert all(m.found for m in result.matches) and "clutter_2" not in {m.truth.name for m in result.matches}
    doc = PerceptionEval((result,), "structured-light").as_dict()
    assert doc["not_required"] == [{"cell": [2, 1], "kind": "cylinder", "clutter": 4, "seed": 33, "name": "clutter_2"}]
