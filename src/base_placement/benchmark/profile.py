"""Where the default (``reach``) strategy's planning time goes: a profile per scene size, of the
first plan of a fresh process and of warm plans (``base-placement bench --profile``).

Each profile is Python's ``cProfile`` over ``plan_placements``, sorted by the time spent in each
function itself (not in what it calls), as shares of the profiled total: the profiler's own
overhead inflates many small calls, so the shares say where the time goes and the benchmark's
timings (:mod:`base_placement.benchmark.run`) say how much there is. The first plan is profiled
in a new interpreter (:mod:`base_placement.benchmark.first_call` writes the scene), after the
planner's import.
"""

from __future__ import annotations

import cProfile
import json
import os
import pstats
import re
import subprocess
import sys
import tempfile
from pathlib import Path

#: Functions listed per profile (the rest are summed as "everything else").
TOP = 12
#: Warm plans profiled per scene (after one unprofiled plan).
WARM_PLANS = 10
#: The stages of a ``reach`` plan, each a function of the planner's (file, name) and all it calls,
#: in the order a plan runs them; the rest of ``plan_placements`` is the plan's own work.
STAGES = (
    ("core/reach_planner.py", "reach_distances"),  # the model's try distances
    ("core/reach_strategy.py", "near_cloud"),     # the points near the object, one pass
    ("core/reach_planner.py", "reach_checks"),    # reach, grasp, swept volume: per try
    ("core/map_checks.py", "routes_from"),         # the route check's regions (kept per map)
    ("core/map_checks.py", "stand_points_free"),   # the map check
    ("core/map_checks.py", "reachable"),           # the route check, per try
    ("core/reach_strategy.py", "body_counts"),    # the body check, round base
    ("core/footprint_checks.py", "footprint_points"),  # the body check, polygon base
    ("core/reach_strategy.py", "_parkable"),       # a differential base's straight-in approach
)
PLAN = ("core/planner.py", "plan_placements")
#: The name of the rest of ``plan_placements`` in :func:`stages`.
OWN_WORK = "the plan's own work"


def rows(profile: cProfile.Profile, plans: int, top: int = TOP) -> list[dict]:
    """The ``top`` functions by own time: ``function`` (file:line name, the package's files
    relative to it), ``ms`` per plan and ``share`` of the profiled total; then the rest."""
    stats = pstats.Stats(profile).stats
    total = sum(v[2] for v in stats.values()) or 1.0
    ranked = sorted(stats.items(), key=lambda kv: -kv[1][2])
    out = [{"function": _name(key), "ms": own / plans * 1e3, "share": own / total}
           for key, (_, _, own, _, _) in ranked[:top]]
    rest = sum(v[2] for _, v in ranked[top:])
    out.append({"function": "everything else", "ms": rest / plans * 1e3, "share": rest / total})
    return out


def stages(profile: cProfile.Profile, plans: int) -> list[dict]:
    """The plan's time by :data:`STAGES` (each function's cumulative time: itself and all it
    calls), ``stage`` (file:name), ``ms`` per plan and ``share`` of ``plan_placements``'s
    cumulative time; the stages a plan did not run are left out, and :data:`OWN_WORK` (the rest:
    checking the inputs, the tries' places and reasons, building the plan's tries) comes last."""
    stats = pstats.Stats(profile).stats
    cumulative: dict[tuple[str, str], float] = {}
    for (file, _, func), (_, _, _, cum, _) in stats.items():
        for stage in (*STAGES, PLAN):
            if func == stage[1] and file.replace("\\", "/").endswith(stage[0]):
                cumulative[stage] = max(cumulative.get(stage, 0.0), cum)  # (Routes.reachable calls RouteRegions')
    total = cumulative.get(PLAN, 0.0) or 1.0
    out = [{"stage": f"{file}:{func}", "ms": cumulative[(file, func)] / plans * 1e3,
            "share": cumulative[(file, func)] / total} for file, func in STAGES if (file, func) in cumulative]
    rest = total - sum(r["ms"] for r in out) * plans / 1e3
    out.append({"stage": OWN_WORK, "ms": rest / plans * 1e3, "share": rest / total})
    return out


def _name(key: tuple) -> str:
    file, line, func = key
    if file == "~":  # a built-in: <method 'sort' of 'numpy.ndarray' objects>, <built-in method ...>
        method = re.fullmatch(r"<method '(\w+)' of '([\w.]+)' objects>", func)
        if method:
            return f"{method[2]}.{method[1]}"
        return re.sub(r"^<built-in (method|function) |>$", "", func).strip("<>")
    parts = Path(file).parts
    if "base_placement" in parts:
        file = "/".join(parts[parts.index("base_placement") + 1:])
    elif "site-packages" in parts:
        file = "/".join(parts[parts.index("site-packages") + 1:])
    return f"{file}:{line} {func}"


def warm_profile(kwargs: dict, plans: int = WARM_PLANS) -> list[dict]:
    """Profile ``plans`` warm calls of ``plan_placements(**kwargs)`` in this process: :func:`rows`."""
    return rows(profile_plans(kwargs, plans), plans)


def profile_plans(kwargs: dict, plans: int = WARM_PLANS) -> cProfile.Profile:
    """Python's profile of ``plans`` warm calls of ``plan_placements(**kwargs)`` (after one
    unprofiled call), for :func:`rows` and :func:`stages`."""
    from base_placement.core.planner import plan_placements

    plan_placements(**kwargs)
    profile = cProfile.Profile()
    profile.enable()
    for _ in range(plans):
        plan_placements(**kwargs)
    profile.disable()
    return profile


def first_profile(cloud, grid, object_position, object_size, robot: str | None = None,
                  timeout: float = 300.0) -> list[dict]:
    """Profile the first ``reach`` plan of a fresh interpreter on this scene (map frame), the
    robot's profile and model loaded before it (:mod:`~base_placement.benchmark.first_call`)."""
    from base_placement.benchmark.first_call import save_scene

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scene.npz"
        save_scene(path, cloud, grid, object_position, object_size)
        src = str(Path(__file__).resolve().parents[2])
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}
        argv = [sys.executable, "-m", __name__, str(path)] + ([robot] if robot else [])
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"first-plan profile failed: {proc.stderr.strip().splitlines()[-1:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _child(scene: str, robot: str | None) -> list[dict]:
    import numpy as np

    from base_placement.core.grid import OccupancyGrid
    from base_placement.core.params import PlannerParams
    from base_placement.core.planner import plan_placements

    if robot:
        import base_placement.robots  # noqa: F401 - imported with the planner, as a process would
    with np.load(scene) as z:
        grid = OccupancyGrid(z["data"], float(z["resolution"]), tuple(z["origin"]), int(z["threshold"]),
                             origin_yaw=float(z["origin_yaw"]))
        cloud, pos, size = z["cloud"], z["object_position"], tuple(z["object_size"])
    reach_map = None  # as in first_call: a robot's profile and model are loaded before the plan
    if robot:
        from base_placement.robots import load_reach_model, load_robot

        profile_ = load_robot(robot)
        params = profile_.planner_params(strategy="reach")
        reach_map = load_reach_model(profile_)
    else:
        params = PlannerParams(strategy="reach")
    profile = cProfile.Profile()
    profile.enable()
    plan_placements(object_position=pos, object_size=size, cloud=cloud, grid=grid, params=params,
                    reach_map=reach_map)
    profile.disable()
    return rows(profile, 1)


if __name__ == "__main__":
    print(json.dumps(_child(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else None)))
