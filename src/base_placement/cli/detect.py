"""``base-placement detect``: the objects on the supporting surface in one RGB-D frame."""

from __future__ import annotations

import math
import time
from pathlib import Path

import typer

from base_placement.cli.options import JSON_OPTION
from base_placement.cli.output import EXIT_USAGE, fail, out, print_json, styled


def detect_command(
    rgb_path: Path = typer.Option(..., "--rgb", help="RGB image (PNG)."),
    depth_path: Path = typer.Option(..., "--depth", help="Depth: 16-bit PNG in millimetres or float32 .npy in metres."),
    camera_path: Path = typer.Option(..., "--camera", help="camera.json (intrinsics and T_map_camera), as `sim export` writes it."),
    as_json: bool = JSON_OPTION,
    figure: Path | None = typer.Option(None, "--figure", help="Write the image with boxes and a top view (PNG)."),
) -> None:
    """Find the supporting plane and the objects standing on it (map frame)."""
    from base_placement.io import validate as files
    from base_placement.io.camerafile import check_frame, load_camera, load_depth, load_rgb
    from base_placement.io.validate import FIGURE_SUFFIXES
    from base_placement.perception import detect_objects

    if figure is not None:  # checked before any work; written after
        files.output_file(figure, "--figure", FIGURE_SUFFIXES)
    camera = load_camera(camera_path)
    depth = load_depth(depth_path)
    rgb = load_rgb(rgb_path)
    check_frame(rgb, None, camera, names=(f"rgb ({rgb_path})", ""))
    check_frame(None, depth, camera, names=("", f"depth ({depth_path})"))
    t0 = time.perf_counter()
    detections = detect_objects(rgb, depth, camera)
    doc = detections.as_dict()
    doc["timing_s"] = {"detect": time.perf_counter() - t0}
    figure_error = None
    if figure is not None:
        from base_placement.viz.detection_figure import plot_detections

        try:
            doc["figure"] = str(plot_detections(rgb, detections, camera, figure))
        except (OSError, ValueError) as exc:
            figure_error = f"could not write figure {figure}: {exc}"
            doc["figure"] = None
    if as_json:
        print_json(doc)
    else:
        _print_human(doc)
    if figure_error:
        fail(figure_error)
        raise typer.Exit(EXIT_USAGE)


def _print_human(doc: dict) -> None:
    from rich.table import Table

    p = doc["plane"]
    n = p["normal"]
    out.print(f"supporting plane at z = {p['height']:.3f} m (normal {n[0]:.3f} {n[1]:.3f} {n[2]:.3f}); "
              f"{doc['dropped_pixels']} invalid depth pixels dropped")
    if not doc["objects"]:
        out.print(styled(("no object stands on the plane", "bold yellow")))
    else:
        table = Table(title="objects on the plane (map frame)")
        for col in ("id", "x (m)", "y (m)", "z (m)", "width (cm)", "depth (cm)", "height (cm)", "footprint",
                    "bbox u0 v0 u1 v1", "points"):
            table.add_column(col, justify="right")
        for o in doc["objects"]:
            x, y, z = o["position"]
            table.add_row(str(o["id"]), f"{x:.3f}", f"{y:.3f}", f"{z:.3f}", f"{o['width'] * 100:.1f}",
                          f"{o['depth'] * 100:.1f}", f"{o['height'] * 100:.1f}", _footprint(o.get("footprint")),
                          " ".join(str(v) for v in o["bbox"]), str(o["points"]))
        out.print(table)
        if doc.get("rejected"):
            out.print("parts rejected as phantoms: " + ", ".join(f"{k} {v}" for k, v in sorted(doc["rejected"].items())))
    out.print(f"detected in {doc['timing_s']['detect'] * 1e3:.0f} ms")
    if doc.get("figure"):
        out.print(f"figure: {doc['figure']}")


def _footprint(fp: dict | None) -> str:
    """``circle 8.2`` (diameter, cm) or ``14.0 x 5.1 @ 30`` (sides in cm, yaw in degrees)."""
    if not fp:
        return "-"
    if fp["kind"] == "circle":
        return f"circle {fp['length'] * 100:.1f}"
    return f"{fp['length'] * 100:.1f} x {fp['width'] * 100:.1f} @ {math.degrees(fp['yaw']):.0f}"
