"""How many large clouds a ROS 2 subscriber gets, best effort against reliable (Fast DDS, loopback).

``python -m base_placement.benchmark.cloud_delivery [--seconds 10] [--points 20000 135045]
[--json]`` (needs the ROS 2 overlay: ``make setup``). For each cloud size and each reliability, a
publisher process sends a ``sensor_msgs/PointCloud2`` of that many float64 points at 5 Hz for
``--seconds`` to a subscriber process in the same reliability, both with Fast DDS's default
transports in a ROS domain of their own, and it prints how many arrived. This is the measurement
behind the ROS 2 node's ``cloud_reliability`` parameter (:mod:`base_placement.ros.ros2.qos`):
135,045 points are the simulator's exported cloud (3.2 MB).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

RATE_HZ = 5.0
RELIABILITIES = ("best_effort", "reliable")


def _qos(reliability: str):
    from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

    return QoSProfile(history=qos_profile_sensor_data.history, depth=5,
                      reliability=ReliabilityPolicy.RELIABLE if reliability == "reliable"
                      else ReliabilityPolicy.BEST_EFFORT)


def _publish(points: int, seconds: float, reliability: str) -> None:
    """Publish a cloud of ``points`` random float64 points at :data:`RATE_HZ` for ``seconds``."""
    import numpy as np
    import rclpy
    from sensor_msgs.msg import PointCloud2, PointField

    rclpy.init()
    node = rclpy.create_node("cloud_delivery_publisher")
    pub = node.create_publisher(PointCloud2, "/points", _qos(reliability))
    fields = [PointField(name=c, offset=8 * i, datatype=PointField.FLOAT64, count=1) for i, c in enumerate("xyz")]
    msg = PointCloud2(height=1, width=points, point_step=24, row_step=24 * points, is_dense=True, fields=fields)
    msg.data = np.random.default_rng(0).random(points * 3).tobytes()
    while pub.get_subscription_count() == 0:  # discovery first: every message counts
        time.sleep(0.05)
    sent, start = 0, time.monotonic()
    while time.monotonic() - start < seconds:
        pub.publish(msg)
        sent += 1
        time.sleep(max(0.0, start + sent / RATE_HZ - time.monotonic()))
    print(json.dumps({"sent": sent}), flush=True)
    time.sleep(1.0)  # let the last ones arrive before the participant goes
    rclpy.shutdown()


def _subscribe(reliability: str) -> None:
    """Count the clouds that arrive until stdin closes (then one more second for stragglers)."""
    import threading

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import PointCloud2

    rclpy.init()
    node = rclpy.create_node("cloud_delivery_subscriber")
    got = []
    node.create_subscription(PointCloud2, "/points", lambda m: got.append(len(m.data)), _qos(reliability))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    closed = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), closed.set()), daemon=True).start()
    print(json.dumps({"ready": True}), flush=True)
    while not closed.is_set():
        executor.spin_once(timeout_sec=0.05)
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    print(json.dumps({"received": len(got)}), flush=True)
    rclpy.shutdown()


def measure(points: int, reliability: str, seconds: float, env: dict[str, str]) -> dict:
    """One publisher and one subscriber process; the clouds sent and received."""
    me = [sys.executable, "-m", "base_placement.benchmark.cloud_delivery"]
    sub = subprocess.Popen([*me, "--role", "sub", "--reliability", reliability],
                           env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        if not json.loads(sub.stdout.readline() or "{}").get("ready"):
            raise RuntimeError("the subscriber process did not start")
        pub = subprocess.run([*me, "--role", "pub", "--points", str(points), "--seconds", str(seconds),
                              "--reliability", reliability], env=env, stdout=subprocess.PIPE, text=True,
                             check=True, timeout=seconds + 60)
        sent = json.loads(pub.stdout.strip().splitlines()[-1])["sent"]
        out, _ = sub.communicate("", timeout=60)  # closing stdin ends the count
        received = json.loads(out.strip().splitlines()[-1])["received"]
    finally:
        if sub.poll() is None:
            sub.kill()
    return {"points": points, "megabytes": round(points * 24 / 1e6, 2), "reliability": reliability,
            "sent": sent, "received": received}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="how long each publisher sends (s)")
    ap.add_argument("--points", type=int, nargs="+", default=[20000, 135045], help="cloud sizes (points)")
    ap.add_argument("--domain", type=int, default=87, help="the ROS domain id to run in")
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ap.add_argument("--role", choices=("pub", "sub"), help=argparse.SUPPRESS)
    ap.add_argument("--reliability", choices=RELIABILITIES, default="best_effort", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.role == "pub":
        _publish(args.points[0], args.seconds, args.reliability)
        return 0
    if args.role == "sub":
        _subscribe(args.reliability)
        return 0

    from base_placement.ros.ros2.overlay import Ros2Unavailable, check_installed, ros2_environment

    try:
        overlay = check_installed()
    except Ros2Unavailable as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    base = dict(os.environ, ROS_DOMAIN_ID=str(args.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env = ros2_environment(overlay, base)
    rows = []
    for points in args.points:
        for reliability in RELIABILITIES:
            rows.append(measure(points, reliability, args.seconds, env))
            if not args.json:
                r = rows[-1]
                print(f"{r['points']:>8} points ({r['megabytes']:.2f} MB) {reliability:>11}: "
                      f"{r['received']:>3} of {r['sent']} arrived", flush=True)
    if args.json:
        print(json.dumps({"rate_hz": RATE_HZ, "seconds": args.seconds, "rows": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
