"""The examples in examples/ run and print what they promise, answer --help without writing
anything, and rank as the command line does."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("script, expect", [
    ("plan_example.py", "yaw="),
    ("sim_pick.py", "stand points"),
])
def test_example_runs(script, expect):
    proc = subprocess.run([sys.executable, str(EXAMPLES / script)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert expect in proc.stdout


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_example_help_prints_usage_and_writes_nothing(script, tmp_path):
    before = {p: p.stat().st_mtime_ns for p in EXAMPLES.rglob("*") if p.is_file()}
    proc = subprocess.run([sys.executable, str(EXAMPLES / script), "--help"], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage:")
    assert {p: p.stat().st_mtime_ns for p in EXAMPLES.rglob("*") if p.is_file()} == before
    assert list(tmp_path.iterdir()) == []


def test_make_dining_room_rebuilds_the_bundled_scene(tmp_path):
    proc = subprocess.run([sys.executable, str(EXAMPLES / "make_dining_room.py"), "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    for name in ("map.yaml", "map.pgm", "cloud.ply", "object.yaml"):
        assert (tmp_path / name).read_bytes() == (EXAMPLES / "dining_room" / name).read_bytes(), name


def test_plan_example_ranks_as_plan_robot_pose_does():
    proc = subprocess.run([sys.executable, str(EXAMPLES / "plan_example.py")], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    api = [(float(x), float(y)) for x, y in re.findall(r"x=([-+\d.]+) y=([-+\d.]+)", proc.stdout)]
    scene = EXAMPLES / "dining_room"
    cli = subprocess.run([sys.executable, "-m", "base_placement.cli.main", "plan", "--map", str(scene / "map.yaml"),
                          "--cloud", str(scene / "cloud.ply"), "--object", "0.2,-0.2,0.79",
                          "--object-size", "0.05,0.1", "--robot-pose", "1.5,-2.0,2.0", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert cli.returncode == 0, cli.stderr
    ranked = [(round(c["x"], 3), round(c["y"], 3)) for c in json.loads(cli.stdout)["candidates"]]
    assert len(api) >= 3 and api == ranked
