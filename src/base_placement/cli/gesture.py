"""``base-placement gesture``: hand gestures in an image or a video, and training the classifier.

    base-placement gesture --image F [--box U0,V0,U1,V1 ...] [--json] [--figure OUT.png] [--model M]
    base-placement gesture --video F [--box ...] [--json] [--model M]
    base-placement gesture train | eval | loso | adapt ...   (see :mod:`base_placement.cli.gesture_models`)
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from base_placement.cli import gesture_models
from base_placement.cli.options import JSON_OPTION
from base_placement.cli.output import err, out, print_json, styled
from base_placement.cli.usage import flag_names
from base_placement.core.errors import FileFormatError, InvalidParameterError
from base_placement.io import validate as files
from base_placement.io.quiet import captured_c_output
from base_placement.io.validate import FIGURE_SUFFIXES

if TYPE_CHECKING:  # NumPy, Rich tables and MediaPipe load when a command runs (issue 18)
    import numpy as np

gesture_app = typer.Typer(help="Hand gestures: Scan (open palm), Point, Stop (fist).",
                          invoke_without_command=True)

MODEL_OPTION = typer.Option(None, "--model", help="Gesture model .npz (default: the shipped one).")
BOX_OPTION = typer.Option(None, "--box", metavar="U0,V0,U1,V1", help="A candidate object's box U0,V0,U1,V1 in pixels (repeatable).")


def _classifier(model: Path | None):
    from base_placement.gesture.mlp import GestureClassifier

    return GestureClassifier.default() if model is None else GestureClassifier.load(model)


def _load_image(path: Path) -> np.ndarray:
    from base_placement.io.images import read_image

    return read_image(path, "--image", "RGB")


def _boxes(box: list[str] | None) -> np.ndarray:
    import numpy as np

    rows = []
    for text in box or []:
        try:
            vals = [float(x) for x in text.split(",")]
        except ValueError:
            vals = []
        if len(vals) != 4 or not np.all(np.isfinite(vals)) or vals[2] < vals[0] or vals[3] < vals[1]:
            raise InvalidParameterError(f"--box {text!r}: give U0,V0,U1,V1 with U0 <= U1 and V0 <= V1")
        rows.append(vals)
    return np.array(rows, float).reshape(-1, 4)


def _hand_doc(hand, classifier, boxes: np.ndarray, size: tuple[int, int]) -> dict:
    from base_placement.gesture.pointing import pointing_ray, select_target

    label, conf = classifier.classify(hand.points)
    ray = pointing_ray(hand.points)
    doc = {"landmarks": hand.points.round(2).tolist(), "handedness": hand.handedness,
           "score": round(hand.score, 4), "label": label, "confidence": round(conf, 4),
           "ray": ray.as_dict()}
    if len(boxes):
        doc["target"] = select_target(ray, boxes, size) if label == "point" else None
    return doc


@gesture_app.callback()
def gesture_command(
    ctx: typer.Context,
    image: Path | None = typer.Option(None, "--image", help="An RGB photograph (PNG, JPEG)."),
    video: Path | None = typer.Option(None, "--video", help="A video file: run the selection loop on it."),
    box: list[str] | None = BOX_OPTION,
    figure: Path | None = typer.Option(None, "--figure", help="Write a PNG with landmarks, rays and boxes (--image)."),
    model: Path | None = MODEL_OPTION,
    mirrored: bool = typer.Option(False, "--mirrored", help="The frames are mirrored (a selfie camera)."),
    stable: int = typer.Option(5, "--stable", min=1, help="Frames out of --window that make a gesture stable (--video)."),
    window: int = typer.Option(6, "--window", min=1, help="Sliding window of frames for debouncing (--video)."),
    timeout: float = typer.Option(30.0, "--timeout", help="Seconds of video before the loop gives up (--video)."),
    as_json: bool = JSON_OPTION,
) -> None:
    """Classify the hands in --image (label, confidence, pointing ray), or run the Scan -> Point
    selection loop over --video."""
    if ctx.invoked_subcommand is not None:
        return
    if (image is None) == (video is None):
        raise InvalidParameterError("give exactly one of --image F or --video F (or use `gesture train`, `gesture eval`, `gesture loso`, `gesture adapt`)")
    boxes = _boxes(box)
    if figure is not None and image is None:
        raise InvalidParameterError("--figure needs --image")
    if figure is not None:
        files.output_file(figure, "--figure", FIGURE_SUFFIXES)
    with flag_names({"timeout_s": "--timeout", "stable": "--stable", "window": "--window"}):
        classifier = _classifier(model)
        if image is not None:
            _run_image(image, boxes, figure, classifier, mirrored, as_json)
        else:
            _run_video(video, boxes, classifier, mirrored, stable, window, timeout, as_json)


def _run_image(path: Path, boxes, figure, classifier, mirrored: bool, as_json: bool) -> None:
    from rich.table import Table

    from base_placement.gesture.landmarks import HandDetector

    rgb = _load_image(path)
    size = (rgb.shape[1], rgb.shape[0])
    with HandDetector("image", mirrored=mirrored) as detector:
        hands = detector.detect(rgb)
    docs = [_hand_doc(h, classifier, boxes, size) for h in hands]
    doc = {"image": str(path), "width": size[0], "height": size[1], "hands": docs}
    if figure is not None:
        from base_placement.viz.gesture_figure import plot_gesture_figure

        targets = [d.get("target") for d in docs if d.get("target") is not None]
        plot_gesture_figure(figure, rgb, docs, boxes, targets[0] if targets else None, title=str(path))
        doc["figure"] = str(figure)
    if as_json:
        print_json(doc)
        return
    table = Table(title=f"{path.name}: {len(docs)} hand(s)")
    for col in ("#", "hand", "label", "confidence", "ray origin", "ray direction", "target"):
        table.add_column(col)
    for i, d in enumerate(docs):
        r = d["ray"]
        table.add_row(str(i), d["handedness"], d["label"], f"{d['confidence']:.2f}",
                      f"({r['origin'][0]:.0f}, {r['origin'][1]:.0f})",
                      f"({r['direction'][0]:+.2f}, {r['direction'][1]:+.2f})",
                      "-" if d.get("target") is None else str(d["target"]))
    out.print(table)
    if figure is not None:
        out.print(f"figure: {figure}")


def _video_frames(path: Path, detector, classifier):
    """Classified frames of a video file (OpenCV decodes it; times from the container)."""
    import cv2

    from base_placement.gesture.selection import ClassifiedHand, GestureFrame

    with captured_c_output():  # FFmpeg's complaints about a bad file: the error below says it
        cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise FileFormatError(f"--video {path}: cannot be opened as a video")
    fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
    try:
        index = 0
        while True:
            with captured_c_output():
                ok, bgr = cap.read()
            if not ok:
                break
            t = index / fps
            hands = detector.detect_video(bgr[..., ::-1], int(round(t * 1000)))
            cls = []
            for h in hands:
                label, conf = classifier.classify(h.points)
                cls.append(ClassifiedHand(label, conf, h.points, h.world))
            index += 1
            yield GestureFrame(t, tuple(cls)), (bgr.shape[1], bgr.shape[0])
    finally:
        cap.release()
    if index == 0:
        raise FileFormatError(f"--video {path}: no frames could be decoded")


def _run_video(path: Path, boxes, classifier, mirrored, stable, window, timeout, as_json) -> None:
    from base_placement.gesture.landmarks import HandDetector
    from base_placement.gesture.selection import SelectionLoop

    files.input_file(path, "--video")
    if stable > window:
        raise InvalidParameterError(f"--stable {stable} must not exceed --window {window}")
    size = [0, 0]
    loop = None
    shown = 0
    with HandDetector("video", mirrored=mirrored) as detector:
        result = None
        for frame, wh in _video_frames(path, detector, classifier):
            if loop is None:
                size[:] = wh
                loop = SelectionLoop(detect=lambda: [tuple(b) for b in boxes], image_size=tuple(size),
                                     window=window, min_count=stable, timeout_s=timeout)
            result = loop.step(frame)
            if not as_json:
                for e in loop.events[shown:]:
                    out.print(f"{e.time_s:7.2f} s  {e.state:<11} {e.message}")
                shown = len(loop.events)
            if result is not None:
                break
        if result is None:
            result = loop.run(()) if loop is not None else None
    doc = {"video": str(path), "status": result.status, "reason": result.reason, "index": result.index,
           "ray": result.ray.as_dict() if result.ray is not None else None,
           "events": [{"time_s": round(e.time_s, 3), "state": e.state, "message": e.message}
                      for e in result.events]}
    if as_json:
        print_json(doc)
        return
    for e in result.events[shown:]:
        out.print(f"{e.time_s:7.2f} s  {e.state:<11} {e.message}")
    out.print(styled((result.status, "bold"), f": {result.reason}"))


gesture_app.command("train")(gesture_models.train_command)
gesture_app.command("eval")(gesture_models.eval_command)
gesture_app.command("loso")(gesture_models.loso_command)
gesture_app.command("adapt")(gesture_models.adapt_command)
