"""The long-bag tf benchmark's equality check, on a shorter recording: the array buffer and
today's reader give the same matrices to the last bit, and the script reports it."""

import json

from tests.ros import requires

requires("rosbags")

import pytest

from base_placement.benchmark import tf_bench


@pytest.mark.parametrize("storage", ["bag", "mcap"])
def test_buffer_equals_todays_reader_on_a_recording(storage, tmp_path):
    path, messages = tf_bench.write_tf_bag(tmp_path / ("tf.bag" if storage == "bag" else "tf_mcap"), storage, samples=1500, seed=3)
    assert messages > 300
    equal, compared = tf_bench.check_equal(path, storage, count=40, seed=3)
    assert equal and compared == 40 * len(tf_bench.PAIRS)


def test_script_prints_both_figures_and_the_verdict(capsys):
    assert tf_bench.main(["--samples", "600", "--repeats", "1", "--lookups", "20", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["equal"] and doc["samples"] >= 600 and doc["reference_s"] > 0 and doc["buffer_s"] > 0
    assert doc["speedup"] == pytest.approx(doc["reference_s"] / doc["buffer_s"])
    assert doc["goal"]["speedup_min"] == 20.0
    with pytest.raises(SystemExit):
        tf_bench.main(["--samples", "5"])
