"""A quick CLI (issue 18): which modules a command imports, checked in a fresh interpreter.

Not a timing test (``tests/cli/measure_startup.py`` measures the times): each command runs in a
new process that reports the modules loaded when it ends. ``--help`` loads none of the heavy
libraries, nor NumPy; ``plan`` on the bundled example loads NumPy, PIL and PyYAML, not SciPy.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "dining_room"
#: What the CLI must not import for nothing: the simulator, the viewers, perception, gestures,
#: ROS, Ray, and the big scientific stacks.
HEAVY = ("scipy.ndimage", "scipy.spatial", "scipy.sparse", "matplotlib", "mujoco", "open3d",
         "mediapipe", "ray", "rosbags", "skimage", "sklearn", "cv2", "foxglove", "mcap")
#: ... and, for --help, nothing beyond Typer and Rich (Typer's pydantic coercion included).
HELP_EXTRA = ("numpy", "scipy", "PIL", "yaml", "pydantic")

REPORT = """
import json, sys
from base_placement.cli.main import main
try:
    code = main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
sys.stdout.flush()
sys.stderr.write("MODULES " + json.dumps({"code": code, "modules": sorted(sys.modules)}) + "\\n")
"""


def loaded(*argv: str) -> tuple[int, set[str]]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, "-c", REPORT, *argv], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=120)
    line = next(x for x in proc.stderr.splitlines() if x.startswith("MODULES "))
    doc = json.loads(line[len("MODULES "):])
    return doc["code"], set(doc["modules"])


def imported(modules: set[str], names: tuple[str, ...]) -> list[str]:
    return [n for n in names if n in modules or any(m.startswith(n + ".") for m in modules)]


@pytest.mark.parametrize("argv", [["--help"], ["plan", "--help"], ["sim", "experiment", "--help"],
                                  ["demo", "--help"], ["gesture", "--help"], ["detect", "--help"]])
def test_help_imports_no_heavy_module(argv):
    code, modules = loaded(*argv)
    assert code in (0, None)
    assert imported(modules, HEAVY + HELP_EXTRA) == [], f"{' '.join(argv)} imported them"


def test_plan_imports_only_what_it_uses():
    code, modules = loaded("plan", "--map", str(EXAMPLE / "map.yaml"), "--cloud", str(EXAMPLE / "cloud.ply"),
                           "--object", "0.2", "-0.2", "0.79", "--object-size", "0.05", "0.1",
                           "--robot-pose", "1.5", "-2.0", "2.0")
    assert code in (0, None)
    assert "base_placement.core.planner" in modules  # it did plan
    # the reach strategy (the default) finds the supporting surface (SciPy's ndimage) and ranks by
    # the navigation's path length (its sparse graphs); the map's disc checks are NumPy alone
    uses = ("scipy.ndimage", "scipy.sparse")
    assert imported(modules, tuple(h for h in HEAVY if h not in uses)) == []


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    """A 640 x 480 RGB-D frame of two objects on a table, ray-cast here (tests/perception/scenes.py)."""
    import numpy as np

    from base_placement.io.camerafile import save_camera
    from base_placement.io.images import save_depth_mm, save_rgb
    from tests.perception.scenes import Cyl, OBox, camera_at, render, room, sensor

    d = tmp_path_factory.mktemp("frame")
    camera = camera_at((0.3, -2.0, 1.1), (0.0, 0.0, 0.74))
    shapes = room() + [OBox((0.1, -0.2, 0.79), (0.05, 0.05, 0.10)), Cyl((-0.15, 0.1), 0.03, 0.74, 0.86)]
    save_depth_mm(sensor(render(shapes, camera), np.random.default_rng(0)), d / "depth.png")
    save_rgb(np.full((480, 640, 3), 128, np.uint8), d / "rgb.png")
    save_camera(camera, d / "camera.json")
    return d


def test_detect_imports_only_what_it_uses(frame):
    code, modules = loaded("detect", "--rgb", str(frame / "rgb.png"), "--depth", str(frame / "depth.png"),
                           "--camera", str(frame / "camera.json"), "--json")
    assert code in (0, None)
    assert "base_placement.perception.detect" in modules  # it did detect
    # OpenCV labels and morphs the parts; nothing else heavy, not SciPy at all, and not pydantic:
    # Typer's coercion of the path values goes without it (cli/coercion.py)
    assert imported(modules, tuple(h for h in HEAVY if h != "cv2") + ("scipy", "pydantic")) == []
    # only the detect command's own module of the CLI's command modules
    others = {f"base_placement.cli.{m}" for m in ("bench", "evaluate", "experiment", "gesture",
                                                  "gesture_models", "plan", "reach", "ros", "sim")}
    assert sorted(others & modules) == []


def test_each_command_alone_is_the_one_in_the_whole_tree():
    from base_placement.cli import main as cli

    def shape(cmd):
        subs = getattr(cmd, "commands", None) or {}
        return ([(p.name, tuple(p.opts), p.required, p.multiple, p.nargs, p.help) for p in cmd.params],
                cmd.help, {name: shape(sub) for name, sub in subs.items()})

    tree = cli.command()
    for name in (*cli.COMMANDS, *cli.GROUPS):
        alone = cli.one_command(name)
        assert alone is not None, name
        assert shape(alone) == shape(tree.commands[name]), name
    assert cli.one_command("no-such-command") is None
