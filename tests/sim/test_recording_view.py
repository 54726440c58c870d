"""A second look in a simulated run's recording: the drive to the viewpoint, then its frame."""

import numpy as np

from base_placement.core.grid import OccupancyGrid
from base_placement.core.pose import Pose2D
from base_placement.sim.navigation import NavResult
from base_placement.sim.recording import DemoRecording
from base_placement.sim.robot import TraceEvent
from tests.perception.scenes import Frame

class Tapes:
    def __init__(self):
        self.tapes = []

    def write(self, tape):
        self.tapes.append(tape)

def test_a_view_writes_the_drive_then_the_frame_and_nothing_without_one():
    tapes = Tapes()
    grid = OccupancyGrid(np.zeros((10, 10), np.int8), 0.1, (0.0, 0.0))
    tape = DemoRecording(tapes, grid, Pose2D(0.1, 0.1, 0.0), 0.0)
    drive = TraceEvent("navigate", 1.0, 0.01, {"goal": {"x": 0.5, "y": 0.5, "yaw": 0.0}},
                       NavResult(True, None, Pose2D(0.5, 0.5, 0.0), 0.6, 2.0))
    frame = Frame(np.zeros((4, 4, 3), np.uint8), np.ones((4, 4), np.float32), None, np.eye(4), 3.5)
    tape.view(frame, [drive])
    start, drove, seen = tapes.tapes
    assert len(drove.drives) == 1 and drove.drives[0].goal == Pose2D(0.5, 0.5, 0.0)
    assert seen.camera.t == 3.5 and seen.camera.depth is frame.depth
    tape.view(None, [drive])  # no viewpoint reached, nothing new driven: no drive and no frame
    assert len(tapes.tapes) == 4 and tapes.tapes[-1].drives == ()
