"""``base-placement reach``: compute a robot's reachability model (the data the ``reach`` strategy uses)."""

from __future__ import annotations

import time
from pathlib import Path

import typer

from base_placement.cli.options import JSON_OPTION, ROBOT_OPTION
from base_placement.cli.output import err, out, print_json


def reach_command(
    robot: str = ROBOT_OPTION,
    out_path: Path = typer.Option(..., "--out", help="The model file to write (.npz)."),
    figure: Path = typer.Option(None, "--figure", help="Also draw the model (.png, .pdf, .svg)."),
    as_json: bool = JSON_OPTION,
) -> None:
    """Compute where the base can stand to grasp (top or side) with the pickup's own static check,
    over surface height, object height, gap to the surface edge and base distance."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
    from rich.table import Table

    from base_placement.core.reachability import KINDS
    from base_placement.io.validate import FIGURE_SUFFIXES, output_file
    from base_placement.robots import load_robot, reach_computer

    profile = load_robot(robot, "--robot")
    output_file(out_path, "--out", (".npz",))
    if figure is not None:
        output_file(figure, "--figure", FIGURE_SUFFIXES)
    compute_map = reach_computer(profile)
    robot = profile.name

    t0 = time.perf_counter()
    with Progress(TextColumn("reachability cells"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                  TimeRemainingColumn(), console=err, transient=True, disable=as_json) as bar:
        task = bar.add_task("cells", total=None)
        model = compute_map(on_cell=lambda done, total: bar.update(task, completed=done, total=total))
    compute_s = time.perf_counter() - t0
    model.save(out_path)
    figures = []
    if figure is not None:
        from base_placement.viz.reach_figure import plot_reach_map

        figures.append(str(plot_reach_map(model, figure)))
    feasible = {k: int((model.margin[k] > 0).sum()) for k in KINDS}
    summary = {"robot": robot, "arm": model.arm.kind, "out": str(out_path), "bytes": out_path.stat().st_size,
               "shape": list(model.shape), "cells": int(model.margin["top"].size),
               "feasible_cells": feasible, "compute_s": compute_s, "figures": figures,
               "axes": {name: [float(a[0]), float(a[-1]), len(a)] for name, a in
                        zip(("surface_height", "object_height", "gap", "distance"), model.axes)}}
    if as_json:
        print_json(summary)
        return
    table = Table(title=f"reachability model of {robot}: {out_path}")
    table.add_column("axis")
    table.add_column("range", justify="right")
    table.add_column("values", justify="right")
    for name, (lo, hi, n) in summary["axes"].items():
        table.add_row(name, f"{lo:.2f}-{hi:.2f} m", str(n))
    out.print(table)
    out.print(f"{summary['cells']:,} cells, feasible: top {feasible['top']:,}, side {feasible['side']:,}; "
              f"{summary['bytes'] / 1024:.0f} kB; computed in {compute_s:.0f} s")
    for f in figures:
        out.print(f"figure: {f}")
