"""Packaging (issue 18): ``python -m build`` makes an sdist and, from it, a wheel that carry the
licence and the shipped data; the wheel installed into a fresh venv, away from the source tree,
plans on the bundled example and reads a hand photograph.

The fresh venv gets the wheel alone (``--no-deps``); its dependencies come from the venv running
this test through ``.pth`` lines naming its site directories (plain paths: the editable
install's own ``.pth`` there is not processed), so nothing is downloaded. The build runs offline
(``--no-isolation``) with this venv's setuptools.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "dining_room"
FIXTURES = ROOT.parent / "shared" / "fixtures" / "hands"
if not FIXTURES.is_dir():
    FIXTURES = Path("/work/shared/fixtures/hands")
PHOTOS = sorted(FIXTURES.glob("*.jpg")) if FIXTURES.is_dir() else []
#: Files the package needs at run time besides its modules (paths inside base_placement/).
SHIPPED = ("py.typed", "robots/hsr/reach.npz", "robots/hsr/profile.yaml", "robots/stretch3/reach.npz",
           "robots/stretch3/profile.yaml", "gesture/models/gesture_mlp.npz",
           "ros/base_placement_msgs/package.xml", "ros/base_placement_msgs/msg/PlacementTry.msg",
           "ros/base_placement_msgs/srv/PlanStandPoints.srv", "ros/base_placement_msgs/action/PickObject.action",
           "ros/ros2/packages/base_placement_msgs/package.xml", "ros/ros2/packages/tf2_msgs/msg/TFMessage.msg",
           "ros/ros2/packages/nav2_msgs/action/NavigateToPose.action")
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "MANIFEST.in", "Makefile", "mkdocs.yml", "src", "examples", "docs",
           "tests")


def _setuptools_new_enough() -> bool:
    try:
        import setuptools
    except ImportError:
        return False
    return int(setuptools.__version__.split(".")[0]) >= 77


def _site_dirs() -> list[str]:
    """This interpreter's site directories (its venv's, and the system's that venv sees), not the
    source tree an editable install or PYTHONPATH adds."""
    return [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages")]


def _run(argv, **kwargs) -> subprocess.CompletedProcess:
    proc = subprocess.run([str(a) for a in argv], capture_output=True, text=True, timeout=300, **kwargs)
    assert proc.returncode == 0, f"{argv[0]} ... exit {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> Path:
    """The sdist and the wheel, built from a copy of the source tree."""
    pytest.importorskip("build")
    if not _setuptools_new_enough():
        pytest.skip("setuptools >= 77 is needed to build offline (pip install 'setuptools>=77')")
    root = tmp_path_factory.mktemp("packaging")
    tree = root / "tree"
    tree.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info", "build", ".hypothesis", ".pytest_cache")
    for name in SOURCES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, tree / name, ignore=ignore)
        elif src.is_file():
            shutil.copy2(src, tree / name)
    _run([sys.executable, "-m", "build", "--no-isolation", "--outdir", root / "dist", tree])
    return root / "dist"


def test_sdist_and_wheel_carry_the_licence_and_the_shipped_data(dist):
    (wheel,) = dist.glob("*.whl")
    (sdist,) = dist.glob("*.tar.gz")
    names = set(zipfile.ZipFile(wheel).namelist())
    for rel in SHIPPED:
        assert f"base_placement/{rel}" in names, rel
    info = next(n for n in names if n.endswith(".dist-info/METADATA"))
    metadata = zipfile.ZipFile(wheel).read(info).decode()
    assert "License-Expression: Apache-2.0" in metadata
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    with tarfile.open(sdist) as tar:
        members = {m.split("/", 1)[1] for m in tar.getnames() if "/" in m}
    for rel in SHIPPED:
        assert f"src/base_placement/{rel}" in members, rel
    assert {"LICENSE", "examples/dining_room/map.yaml", "examples/dining_room/cloud.ply"} <= members


def test_the_wheel_runs_from_a_fresh_venv(dist, tmp_path):
    (wheel,) = dist.glob("*.whl")
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv])
    py = venv / "bin" / "python"
    site = Path(_run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).stdout.strip())
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["MUJOCO_GL"] = "egl"
    _run([sys.executable, "-m", "pip", "--python", py, "install", "-q", "--no-deps", "--no-index", wheel], env=env)
    # only now: pip would take the editable install it finds there for this one, and skip it
    (site / "shared_dependencies.pth").write_text("".join(f"{p}\n" for p in _site_dirs()))
    where = _run([py, "-c", "import base_placement; print(base_placement.__file__)"], env=env, cwd=tmp_path)
    assert Path(where.stdout.strip()).is_relative_to(venv), where.stdout  # not the source tree

    cli = venv / "bin" / "base-placement"
    plan = _run([cli, "plan", "--map", EXAMPLE / "map.yaml", "--cloud", EXAMPLE / "cloud.ply",
                 "--object", "0.2", "-0.2", "0.79", "--object-size", "0.05", "0.1",
                 "--robot-pose", "1.5", "-2.0", "2.0", "--strategy", "reach", "--json"], env=env, cwd=tmp_path)
    doc = json.loads(plan.stdout)
    assert doc["candidates"] and doc["params"]["strategy"] == "reach"  # the shipped reachability model
    if not PHOTOS:
        pytest.skip(f"no hand photographs in {FIXTURES}")
    hands = _run([cli, "gesture", "--image", PHOTOS[0], "--json"], env=env, cwd=tmp_path)
    doc = json.loads(hands.stdout)
    assert doc["hands"] and all(h["label"] == "none" for h in doc["hands"])  # thumbs up: no gesture
