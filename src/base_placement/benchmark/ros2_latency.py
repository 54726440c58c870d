"""The ROS 2 node's ``plan_stand_points`` latency against a real DDS graph (Fast DDS, loopback).

``python -m base_placement.benchmark.ros2_latency [--points 17000 300000] [--requests 200]
[--json]`` (``make bench-ros2``; needs the ROS 2 overlay: ``make setup``). It starts the planner
node as ``base-placement ros2 node`` (default parameters: the HSR profile, the ``reach``
strategy), a client process and a camera process, each with an rclpy node of its own, all with
Fast DDS's default transports in a ROS domain of their own (a lock file per domain id under
``/tmp``). The camera publishes the synthetic dining room's map
(:mod:`base_placement.synthetic`, 5.6 x 6.6 m at 5 cm, latched), ``/tf_static`` (map -> camera
optical frame, map -> ``base_link``) and the head camera's cloud in the camera's optical frame
(reliable QoS, as camera drivers publish), drawn from the 640 x 480 frame at each ``--points``
size. For each size the client times ``--requests`` identical requests, one after another, as
it sees them (send to response), in two cases:

* ``still``: the cloud is published once (the node's kept state is reused: the request is the
  plan and the reply);
* ``streaming``: the camera publishes the cloud at ``--rate`` Hz (every new frame is converted
  and transformed once, on its arrival, off the request path).

Arguments after ``--`` are the node's ROS arguments (``-- -p strategy:=paper``); their ``-p``
values are the planner's below too. After each request the client times
:func:`~base_placement.core.planner.plan_placements` alone in its own process on the same inputs
(the part of the latency that is the planner's, not the node's; run for run, so that the
machine's load weighs on both alike) and prints median and 95th percentile (ms), p95 / median,
the node's share (median minus the planner's) and the targets met or not.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from base_placement.ros.ros2.processes import own_domain, stop

#: Targets (ms) of the median per cloud size (the nearest size at most this many points) and
#: the ratio p95 / median.
TARGET_MEDIAN_MS = ((20_000, 25.0), (400_000, 60.0))
TARGET_P95_RATIO = 2.0
CAMERA = "head_rgbd_sensor_rgb_frame"
START = (1.6, -1.9, 2.0)  # the robot's base in the map (x, y, yaw)
CASES = ("still", "streaming")


def target_median_ms(points: int) -> float | None:
    """The median target (ms) for a cloud of ``points`` (None beyond the largest size)."""
    return next((ms for limit, ms in TARGET_MEDIAN_MS if points <= limit), None)


def process_cpu_s(pid: int) -> float:
    """CPU time (user + system, s) that process ``pid`` has used, all its threads (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def percentile_row(points: int, case: str, seconds: list[float], plan_s: list[float],
                   node_cpu_s: float | None = None, plan_cpu_s: float | None = None) -> dict:
    """Median and p95 (ms) of the node's latencies and of ``plan_placements`` alone, with the
    ratio p95 / median and whether the targets are met; with ``node_cpu_s`` (the node process's
    CPU time over the requests) and ``plan_cpu_s`` (the planner's alone over as many calls) the
    CPU time a request costs the node and the planner (ms, per request: what the latency would
    be on an idle machine, less the waits between processes)."""
    ms = np.asarray(seconds) * 1e3
    median, p95 = float(np.median(ms)), float(np.percentile(ms, 95))
    target = target_median_ms(points)
    plan_ms = float(np.median(np.asarray(plan_s) * 1e3)) if plan_s else None
    return {"points": points, "case": case, "requests": len(ms), "median_ms": round(median, 2),
            "p95_ms": round(p95, 2), "p95_over_median": round(p95 / median, 2),
            "plan_placements_median_ms": None if plan_ms is None else round(plan_ms, 2),
            "node_overhead_ms": None if plan_ms is None else round(median - plan_ms, 2),
            "node_cpu_ms": None if node_cpu_s is None else round(1e3 * node_cpu_s / len(ms), 2),
            "plan_placements_cpu_ms": None if plan_cpu_s is None else round(1e3 * plan_cpu_s / len(ms), 2),
            "target_median_ms": target,
            "met": bool((target is None or median <= target) and p95 / median <= TARGET_P95_RATIO)}


# -- the client process (in the ROS 2 overlay) ----------------------------------------------------

def _scene(points: int, seed: int = 0):
    """The dining room's map, its camera pose, and ``points`` points of its 640 x 480 cloud (a
    seeded subset) in the camera's optical frame; the object and its size."""
    from base_placement.synthetic import dining_scene, scene_cloud, scene_grid

    scene = dining_scene(seed=seed)
    cloud = scene_cloud(scene)
    if points < len(cloud):
        cloud = cloud[np.sort(np.random.default_rng(seed).choice(len(cloud), points, replace=False))]
    T_cam_map = np.linalg.inv(scene.T_map_camera)
    local = cloud @ T_cam_map[:3, :3].T + T_cam_map[:3, 3]
    return scene, scene_grid(scene), cloud, local


def node_values(node_args: list[str]) -> dict:
    """The ``-p name:=value`` pairs of the node's ROS arguments (values read as YAML, as ROS 2
    reads them); other arguments are not read."""
    import yaml

    values = {}
    for flag, pair in zip(node_args, node_args[1:]):
        if flag in ("-p", "--param") and ":=" in pair:
            name, value = pair.split(":=", 1)
            values[name] = yaml.safe_load(value)
    return values


def _planner_alone(scene, grid, cloud, values: dict):
    """A function that times one ``plan_placements`` on the node's inputs (its parameters from
    ``values``, the same start), in seconds; called once here (the first call)."""
    from base_placement.core.planner import plan_placements
    from base_placement.core.pose import Pose2D
    from base_placement.ros.node_core import parameters
    from base_placement.ros.node_core.blas import one_blas_thread

    one_blas_thread()  # as the node runs it (node_core.blas)
    params, settings = parameters.configure(values)
    reach_map = parameters.reach_model(settings, params)
    kwargs = dict(object_position=np.array(scene.object_position), object_size=scene.object_size,
                  cloud=cloud, grid=grid, params=params, start=Pose2D(*START), reach_map=reach_map)

    def timed() -> tuple[float, float]:
        t0, c0 = time.perf_counter(), time.process_time()
        plan_placements(**kwargs)
        return time.perf_counter() - t0, time.process_time() - c0

    timed()
    return timed


def _camera(args) -> None:
    """The camera and the map server: on each JSON line ``{"points": N, "stream": bool}`` from
    stdin, publish the scene's map (latched), ``/tf_static`` and its cloud of ``N`` points in the
    camera's optical frame (once, or from then on at ``--rate`` Hz); answer ``{"ok": true}``."""
    import threading

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from base_placement.core.pose import Pose2D
    from base_placement.ros.convert import cloud_to_msg, grid_to_msg, matrix_to_transform, pose2d_to_matrix
    from base_placement.ros.ros2.node import RclpyFactory
    from nav_msgs.msg import OccupancyGrid
    from sensor_msgs.msg import PointCloud2
    from tf2_msgs.msg import TFMessage

    rclpy.init()
    node = rclpy.create_node("base_placement_latency_camera")
    f = RclpyFactory()
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
    map_pub = node.create_publisher(OccupancyGrid, "/map", latched)
    tf_pub = node.create_publisher(TFMessage, "/tf_static", QoSProfile(
        depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE))
    cloud_pub = node.create_publisher(PointCloud2, "/points", QoSProfile(depth=5))  # reliable, as drivers
    now = lambda: node.get_clock().now().nanoseconds  # noqa: E731
    state = {"msg": None, "stream": False}

    def publish_cloud():
        if state["msg"] is not None and state["stream"]:
            state["msg"].header.stamp = f.time(now())  # a camera's frames differ only in their stamp here
            cloud_pub.publish(state["msg"])

    node.create_timer(1.0 / args.rate, publish_cloud)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    threading.Thread(target=executor.spin, daemon=True).start()
    print(json.dumps({"ok": "started"}), flush=True)
    for line in sys.stdin:
        cmd = json.loads(line)
        scene, grid, _, local = _scene(int(cmd["points"]))
        state["stream"] = False
        map_pub.publish(grid_to_msg(grid, f, frame="map", stamp_ns=now()))
        transforms = [f.new("geometry_msgs/TransformStamped", header=f.header("map", now()), child_frame_id=child,
                            transform=matrix_to_transform(T, f))
                      for child, T in ((CAMERA, scene.T_map_camera), ("base_link", pose2d_to_matrix(Pose2D(*START))))]
        tf_pub.publish(TFMessage(transforms=transforms))
        deadline = time.monotonic() + 60
        while not any(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                      for i in node.get_subscriptions_info_by_topic("/points")) and time.monotonic() < deadline:
            time.sleep(0.05)  # the node's reliable subscription first (cloud_reliability auto takes
            # reliable within a second of seeing this publisher): a cloud sent once must arrive
        state["msg"] = cloud_to_msg(local, f, frame=CAMERA, stamp_ns=now())
        cloud_pub.publish(state["msg"])
        state["stream"] = bool(cmd["stream"])
        print(json.dumps({"ok": True}), flush=True)
    executor.shutdown(timeout_sec=1.0)
    rclpy.try_shutdown()


def _client(args) -> None:
    """Start the camera process, time the requests for each size and case, print one JSON row a
    line."""
    import threading

    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from base_placement.ros.ros2.node import RclpyFactory
    from base_placement_msgs.srv import PlanStandPoints

    camera = subprocess.Popen([sys.executable, "-m", "base_placement.benchmark.ros2_latency", "--role", "camera",
                               "--rate", str(args.rate)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def tell_camera(**cmd):
        camera.stdin.write(json.dumps(cmd) + "\n")
        camera.stdin.flush()
        if not json.loads(camera.stdout.readline() or "{}").get("ok"):
            raise RuntimeError("the camera process did not answer")

    rclpy.init()
    node = rclpy.create_node("base_placement_latency_client")
    f = RclpyFactory()
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    client = node.create_client(PlanStandPoints, "/base_placement/plan_stand_points")
    # the executor spins in a thread of its own and each reply wakes the waiting caller (as the
    # node's own action clients wait): rclpy's spin_until_future_complete, called once per
    # request on one executor, costs the caller more with every request it has made (on an
    # empty service here: 1.5 ms a request at first, 17 ms after 1,200), which would be timed
    # as the node's
    spinning = threading.Thread(target=executor.spin, name="latency-client", daemon=True)
    spinning.start()

    def call(request, timeout=60.0):
        replied = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _future: replied.set())
        if not replied.wait(timeout):
            raise TimeoutError("no answer to plan_stand_points in 60 s")
        return future.result()

    try:
        if not json.loads(camera.stdout.readline() or "{}").get("ok"):
            raise RuntimeError("the camera process did not start")
        deadline = time.monotonic() + 120
        while not client.wait_for_service(timeout_sec=0.2):
            if time.monotonic() > deadline:
                raise TimeoutError("the node's plan_stand_points service did not appear")
        for points in args.points:
            scene, grid, cloud, _ = _scene(points)
            x, y, z = scene.object_position
            request = PlanStandPoints.Request(
                object=f.new("geometry_msgs/PointStamped", header=f.header("map", 0),
                             point=f.new("geometry_msgs/Point", x=float(x), y=float(y), z=float(z))),
                width=float(scene.object_size[0]), height=float(scene.object_size[1]))
            planner_alone = _planner_alone(scene, grid, cloud, json.loads(args.node_values))
            for case in args.cases:
                tell_camera(points=points, stream=case == "streaming")
                # warm up: the node plans on this cloud (it came, tf came), for a second at least
                settled, count, reply = time.monotonic() + 1.0, 0, None
                deadline, again = time.monotonic() + 60, time.monotonic() + 5.0
                while time.monotonic() < deadline and not (
                        reply is not None and reply.success and reply.costs and count >= args.warmup
                        and time.monotonic() >= settled):
                    reply, count = call(request), count + 1
                    if not reply.success and time.monotonic() > again:  # (a cloud lost in discovery)
                        tell_camera(points=points, stream=case == "streaming")
                        settled, again = time.monotonic() + 1.0, time.monotonic() + 5.0
                if reply is None or not reply.success:
                    raise RuntimeError(f"the node did not plan: {reply.message if reply else 'no reply'}")
                seconds, plan_s, node_cpu, plan_cpu = [], [], 0.0, 0.0
                for _ in range(args.requests):  # each request, then the planner alone: the load weighs on both
                    c0, t0 = process_cpu_s(args.node_pid), time.perf_counter()
                    reply = call(request)
                    seconds.append(time.perf_counter() - t0)
                    node_cpu += process_cpu_s(args.node_pid) - c0
                    if not reply.success:
                        raise RuntimeError(f"a request failed: {reply.message}")
                    wall, cpu = planner_alone()
                    plan_s.append(wall)
                    plan_cpu += cpu
                print(json.dumps(percentile_row(len(cloud), case, seconds, plan_s, node_cpu, plan_cpu)), flush=True)
    finally:
        camera.stdin.close()
        try:
            camera.wait(10)
        except subprocess.TimeoutExpired:
            camera.kill()
        executor.shutdown(timeout_sec=1.0)
        spinning.join(5.0)
        node.destroy_node()
        rclpy.try_shutdown()


# -- the parent process --------------------------------------------------------------------------

def run(points: list[int], requests: int, warmup: int, rate: float, cases: list[str],
        node_args: list[str], progress=None, node_log: Path | None = None,
        node_src: Path | None = None) -> list[dict]:
    """Start the node and the client in a domain of their own; the client's rows. The node's
    output goes to ``node_log`` (default: a temporary file); ``node_src``: a source tree
    (its ``src`` directory) the node is run from instead of this one, to compare versions."""
    from base_placement.ros.ros2.overlay import check_installed, ros2_environment

    say = progress or (lambda _msg: None)
    overlay = check_installed()
    with own_domain() as domain, tempfile.TemporaryDirectory(prefix="bp-ros2-latency-") as tmp:
        env = {k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"}
        env.update({"ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
                    "ROS_LOG_DIR": str(Path(tmp) / "log"), "ROS_HOME": tmp})
        log = node_log or Path(tmp) / "node.log"
        say(f"starting the node (ROS domain {domain})")
        node_env = dict(env)
        if node_src is not None:  # another version's node, the same client and camera
            node_env["PYTHONPATH"] = os.pathsep.join([str(node_src), env.get("PYTHONPATH", "")])
        node = subprocess.Popen([sys.executable, "-m", "base_placement.cli.main", "ros2", "node", "--ros-args",
                                 *node_args], env=node_env, start_new_session=True, stdout=log.open("w"),
                                stderr=subprocess.STDOUT)
        try:
            cmd = [sys.executable, "-m", "base_placement.benchmark.ros2_latency", "--role", "client",
                   "--requests", str(requests), "--warmup", str(warmup), "--rate", str(rate),
                   "--points", *map(str, points), "--cases", *cases,
                   "--node-values", json.dumps(node_values(node_args)), "--node-pid", str(node.pid)]
            client = subprocess.Popen(cmd, env=ros2_environment(overlay, env), stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True, start_new_session=True)
            rows = []
            try:
                for line in client.stdout:
                    rows.append(json.loads(line))
                    r = rows[-1]
                    say(f"{r['points']} points, {r['case']}: median {r['median_ms']:.1f} ms")
                _, err = client.communicate(timeout=60)
            finally:
                stop(client)
            if client.returncode != 0:
                raise RuntimeError(f"the client failed: {err.strip().splitlines()[-1] if err.strip() else client.returncode}"
                                   f"; node log: {log.read_text()[-800:]}")
        finally:
            stop(node)
    return rows


def format_rows(rows: list[dict], load: float | None = None) -> str:
    """The figures as a table, with the targets (and the machine's load average before)."""
    def ms(value) -> str:
        return f"{value:>6.1f}ms" if value is not None else f"{'-':>8}"

    lines = [f"{'points':>8} {'cloud':>9} {'median':>8} {'p95':>8} {'p95/med':>7} {'planner':>8} "
             f"{'node':>8} {'node cpu':>8} {'plan cpu':>8}  target"]
    for r in rows:
        target = f"median <= {r['target_median_ms']:g} ms, " if r["target_median_ms"] else ""
        lines.append(f"{r['points']:>8} {r['case']:>9} {ms(r['median_ms'])} {ms(r['p95_ms'])} "
                     f"{r['p95_over_median']:>7.2f} {ms(r['plan_placements_median_ms'])} "
                     f"{ms(r['node_overhead_ms'])} {ms(r.get('node_cpu_ms'))} "
                     f"{ms(r.get('plan_placements_cpu_ms'))}  {target}p95/median <= {TARGET_P95_RATIO:g}: "
                     f"{'met' if r['met'] else 'NOT met'}")
    lines.append("planner: plan_placements alone on the same inputs (median wall time); node: median - "
                 "planner (message conversion, tf, the reply, DDS and the executors); node cpu: the "
                 "node process's CPU time a request (all threads), plan cpu: the planner's alone")
    if load is not None:
        lines.append(f"load average before the run: {load:.1f} on {os.cpu_count()} cores (other work "
                     "on the machine weighs on the wall times; CPU times much less)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], allow_abbrev=False)
    ap.add_argument("--points", type=int, nargs="+", default=[17_000, 300_000], help="cloud sizes (points)")
    ap.add_argument("--requests", type=int, default=200, help="timed requests per size and case")
    ap.add_argument("--warmup", type=int, default=5, help="untimed requests before them")
    ap.add_argument("--rate", type=float, default=5.0, help="the streaming camera's rate (Hz)")
    ap.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES), help="which cloud cases")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ap.add_argument("--node-log", type=Path, help="keep the node's output in this file")
    ap.add_argument("--node-src", type=Path, help="run the node from this source tree's src directory "
                    "(another version, e.g. from git archive), the client and camera from this one")
    ap.add_argument("--role", choices=("client", "camera"), help=argparse.SUPPRESS)
    ap.add_argument("--node-values", default="{}", help=argparse.SUPPRESS)
    ap.add_argument("--node-pid", type=int, help=argparse.SUPPRESS)
    args, node_args = ap.parse_known_args(argv)
    bad = [n for n in args.points if not 1 <= n <= 307_200]
    if bad or args.requests < 1 or args.warmup < 0 or not args.rate > 0:
        what = (f"--points must be 1..307200 (the 640 x 480 frame), got {bad[0]}" if bad else
                "--requests must be >= 1, --warmup >= 0 and --rate > 0")
        print(f"error: {what}", file=sys.stderr)
        return 2
    if args.role == "client":
        _client(args)
        return 0
    if args.role == "camera":
        _camera(args)
        return 0
    if node_args and node_args[0] != "--":
        print(f"error: unknown argument(s) {' '.join(node_args)} (the node's ROS arguments go after --)",
              file=sys.stderr)
        return 2
    node_args = node_args[1:]
    from base_placement.ros.ros2.overlay import Ros2Unavailable

    load = os.getloadavg()[0]
    try:
        rows = run(args.points, args.requests, args.warmup, args.rate, args.cases, node_args,
                   progress=None if args.json else (lambda m: print(m, file=sys.stderr, flush=True)),
                   node_log=args.node_log, node_src=args.node_src)
    except Ros2Unavailable as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps({"rows": rows, "load_average_before": round(load, 2), "cpus": os.cpu_count(),
                          "targets": {"median_ms": dict((str(k), v) for k, v in TARGET_MEDIAN_MS),
                                                     "p95_over_median_max": TARGET_P95_RATIO},
                          "met": all(r["met"] for r in rows)}))
    else:
        print(format_rows(rows, load))
    return 0


if __name__ == "__main__":
    sys.exit(main())
