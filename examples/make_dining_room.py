"""Regenerate the bundled example scene in examples/dining_room/ (map + cloud + object).

    .venv/bin/python examples/make_dining_room.py [--out DIR]

The scene is the synthetic dining room of :mod:`base_placement.synthetic`: the paper's table with
clutter and a chair, seen by a 160 x 120 depth camera (a small cloud, to keep the repository light).
"""

import argparse
from pathlib import Path

import yaml

from base_placement.io.cloudfile import save_cloud
from base_placement.io.mapfile import save_map
from base_placement.synthetic import dining_scene, scene_cloud, scene_grid

OUT = Path(__file__).resolve().parent / "dining_room"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT,
                        help="folder for map.yaml, map.pgm, cloud.ply and object.yaml (default: %(default)s)")
    out = parser.parse_args().out
    out.mkdir(parents=True, exist_ok=True)
    scene = dining_scene(seed=0, width=160, height=120)
    save_map(scene_grid(scene), out / "map.yaml")
    save_cloud(scene_cloud(scene), out / "cloud.ply")
    x, y, z = scene.object_position
    (out / "object.yaml").write_text(yaml.safe_dump(
        {"position": [x, y, z], "size": list(scene.object_size),
         "robot_pose": [1.5, -2.0, 2.0]}, sort_keys=False))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
