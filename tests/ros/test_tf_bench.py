"""The long-bag tf benchmark's equality check, on a shorter recording: the array buffer and
today's reader give the same matrices to the last bit, and the script reports it."""

import json

from tests.ros import requires

requires("rosbags")

import pytest

from base_placement.benchmark import tf_bench


@pytest.mark.parametrize("storage, split, compression", [
    ("bag", False, "none"), ("bag", True, "lz4"), ("bag", True, "bz2"), ("mcap", False, "none")])
def test_buffer_equals_todays_reader_on_a_recording(storage, split, compression, tmp_path):
    path, messages = tf_bench.write_tf_bag(tmp_path / ("tf.bag" if storage == "bag" else "tf_mcap"),
                                           storage, samples=1500, seed=3, split=split,
                                           compression=compression)
    assert messages > (1400 if split else 300)
    equal, compared = tf_bench.check_equal(path, storage, count=40, seed=3)
    assert equal and compared == 40 * len(tf_bench.PAIRS)


def test_script_prints_both_figures_and_the_verdict(capsys):
    assert tf_bench.main(["--samples", "600", "--repeats", "1", "--lookups", "20", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["equal"] and doc["samples"] >= 600 and doc["reference_s"] > 0 and doc["buffer_s"] > 0
    assert doc["speedup"] == pytest.approx(doc["reference_s"] / doc["buffer_s"])
    assert doc["goal"]["speedup_min"] == 20.0
    assert doc["one_per_message"] is False and doc["compression"] == "none"
    assert 0 < doc["rosbags_open_s"] and 0 < doc["rosbags_read_s"]
    with pytest.raises(SystemExit):
        tf_bench.main(["--samples", "5"])
