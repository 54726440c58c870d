"""``base-placement detect``: the objects on the supporting surface in one RGB-D frame."""

from __future__ import annotations

import time
from pathlib import Path

import typer
from rich.table import Table

from base_placement.cli.options import JSON_OPTION
from base_placement.cli.output import EXIT_USAGE, fail, out, print_json, styled
from base_placement.io import validate as files
from base_placement.io.validate import FIGURE_SUFFIXES


def detect_command(
    rgb_path: Path = typer.Option(..., "--rgb", help="RGB image (PNG)."),
    depth_path: Path = typer.Option(..., "--depth", help="Depth: 16-bit PNG in millimetres or float32 .npy in metres."),
    camera_path: Path = typer.Option(..., "--camera", help="camera.json (intrinsics and T_map_camera), as `sim export` writes it."),
    as_json: bool = JSON_OPTION,
    figure: Path | None = typer.Option(None, "--figure", help="Write the image with boxes and a top view (PNG)."),
) -> None:
    """Find the supporting plane and the objects standing on it (map frame)."""
    from base_placement.io.camerafile import check_frame, load_camera, load_depth, load_rgb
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
    p = doc["plane"]
    n = p["normal"]
    out.print(f"supporting plane at z = {p['height']:.3f} m (normal {n[0]:.3f} {n[1]:.3f} {n[2]:.3f}); "
              f"{doc['dropped_pixels']} invalid depth pixels dropped")
    if not doc["objects"]:
        out.print(styled(("no object stands on the plane", "bold yellow")))
    else:
        table = Table(title="objects on the plane (map frame)")
        for col in ("id", "x (m)", "y (m)", "z (m)", "width (cm)", "height (cm)", "bbox u0 v0 u1 v1", "points"):
            table.add_column(col, justify="right")
        for o in doc["objects"]:
            x, y, z = o["position"]
            table.add_row(str(o["id"]), f"{x:.3f}", f"{y:.3f}", f"{z:.3f}", f"{o['width'] * 100:.1f}",
                          f"{o['height'] * 100:.1f}", " ".join(str(v) for v in o["bbox"]), str(o["points"]))
        out.print(table)
    out.print(f"detected in {doc['timing_s']['detect'] * 1e3:.0f} ms")
    if doc.get("figure"):
        out.print(f"figure: {doc['figure']}")
