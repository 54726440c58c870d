"""Measure how quickly the CLI answers, as whole processes (not a test).

Run: ``.venv/bin/python tests/cli/measure_startup.py [RUNS]`` from the repository (default 10 runs).
Each command is started RUNS times after one warm-up run, in turn with the others (so a drift in
the machine's speed touches them all alike); it prints min / median / max wall seconds, the median
CPU seconds (user + system, the operating system's accounting of the finished child), and the ratio
of each median wall time to that of the bare interpreter (``python -c pass``), measured in the same
run: the ratio says how much the command costs over starting Python at all, on any machine.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "dining_room"
#: The console script beside this interpreter (as users run it), else the module.
SCRIPT = Path(sys.executable).parent / "base-placement"
CLI = [str(SCRIPT)] if SCRIPT.is_file() else [sys.executable, "-m", "base_placement.cli.main"]
COMMANDS = {
    "python -c pass (reference)": [sys.executable, "-c", "pass"],
    "base-placement --help": [*CLI, "--help"],
    "base-placement plan --help": [*CLI, "plan", "--help"],
    "base-placement plan (bundled example)": [
        *CLI, "plan", "--map", str(EXAMPLE / "map.yaml"), "--cloud", str(EXAMPLE / "cloud.ply"),
        "--object", "0.2", "-0.2", "0.79", "--object-size", "0.05", "0.1",
        "--robot-pose", "1.5", "-2.0", "2.0"],
}
COMMANDS["base-placement plan --strategy paper"] = [*COMMANDS["base-placement plan (bundled example)"],
                                                     "--strategy", "paper"]
TARGETS_S = {"base-placement --help": 0.3, "base-placement plan --help": 0.3,
             "base-placement plan (bundled example)": 0.8, "base-placement plan --strategy paper": 0.8}


def run_once(argv: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of one whole run of ``argv`` (its output discarded)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True,
                   env={**os.environ, "COLUMNS": "100"})
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(runs: int) -> None:
    for argv in COMMANDS.values():  # warm-up: page cache, .pyc files
        run_once(argv)
    walls: dict[str, list[float]] = {name: [] for name in COMMANDS}
    cpus: dict[str, list[float]] = {name: [] for name in COMMANDS}
    for _ in range(runs):
        for name, argv in COMMANDS.items():
            wall, cpu = run_once(argv)
            walls[name].append(wall)
            cpus[name].append(cpu)
    ref = statistics.median(walls["python -c pass (reference)"])
    print(f"{runs} runs each, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
    print(f"{'command':40s} {'wall min':>9s} {'median':>8s} {'max':>8s} {'cpu med':>8s} {'x python':>9s} target")
    for name in COMMANDS:
        w = walls[name]
        med = statistics.median(w)
        target = TARGETS_S.get(name)
        verdict = "" if target is None else f"< {target:g} s: {'met' if med < target else 'MISSED'}"
        print(f"{name:40s} {min(w):9.3f} {med:8.3f} {max(w):8.3f} {statistics.median(cpus[name]):8.3f} "
              f"{med / ref:9.1f} {verdict}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
