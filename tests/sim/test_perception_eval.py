"""`eval perception`: the summary document and the CLI's errors."""

from base_placement.cli.main import main
from base_placement.sim.perception_eval import run_perception_eval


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
