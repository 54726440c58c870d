"""Hand-shape families for the synthetic data: joint-angle distributions of each gesture.

Each family samples :class:`~base_placement.gesture.hand_model.HandPose` batches within anatomical
limits (degrees below; MCP flexion -20..95, PIP 0..110, DIP 0..80 and coupled to PIP, MCP abduction
+-25, thumb CMC radial abduction 0..90 and palmar abduction 0..75, thumb MCP 0..60, IP -10..80).
The three gestures the robot obeys are ``scan`` (open palm), ``point`` (index extended, the other
fingers curled: straight, held loosely, or bent forward at the knuckle) and ``stop`` (closed
fist); every other family is labelled ``none`` so that a stray
hand never moves the robot. Gaps are kept between a gesture's ranges and the nearest ``none``
family (e.g. a pointing thumb is abducted at most 45 degrees, an L shape's at least 60).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from base_placement.gesture.hand_model import HandPose

LABELS = ("scan", "point", "stop", "none")

Range = tuple[float, float]
EXTENDED: tuple[Range, Range] = ((-20.0, 25.0), (0.0, 25.0))   # MCP, PIP
CURLED: tuple[Range, Range] = ((60.0, 95.0), (80.0, 110.0))
LOOSE_CURL: tuple[Range, Range] = ((50.0, 95.0), (70.0, 110.0))  # the other fingers while pointing
LOOSER_CURL: tuple[Range, Range] = ((40.0, 95.0), (55.0, 110.0))  # ... held loosely
POINTING: tuple[Range, Range] = ((-15.0, 30.0), (0.0, 38.0))  # a pointing index, straight or a little bent
FORWARD: tuple[Range, Range] = ((45.0, 90.0), (0.0, 25.0))  # an index held out of the palm's plane
HALF: tuple[Range, Range] = ((35.0, 55.0), (35.0, 65.0))
BENT: tuple[Range, Range] = ((0.0, 45.0), (50.0, 100.0))  # hook: PIP bent, MCP straight-ish


def _u(rng: np.random.Generator, r: Range, n: int) -> np.ndarray:
    return np.radians(rng.uniform(r[0], r[1], n))


class _Builder:
    """Accumulates per-finger choices for a batch of ``n`` hands, then emits a HandPose."""

    def __init__(self, n: int, rng: np.random.Generator) -> None:
        self.n, self.rng = n, rng
        self.flex = np.zeros((n, 4, 3))
        self.spread = np.zeros((n, 4))
        self.thumb = np.zeros((n, 4))  # yaw, lift, mcp, ip
        self.spread_fingers(together=rng.random(n) < 0.4)
        self.thumb_tucked()

    def finger(self, i: int, state: tuple[Range, Range], mask: np.ndarray | None = None) -> _Builder:
        """Set finger i (0 index .. 3 pinky) to a flexion state; DIP follows PIP (x 0.5-0.85)."""
        m = np.ones(self.n, bool) if mask is None else mask
        mcp, pip = _u(self.rng, state[0], self.n), _u(self.rng, state[1], self.n)
        dip = pip * self.rng.uniform(0.5, 0.85, self.n) + np.radians(self.rng.normal(0, 5, self.n))
        self.flex[m, i] = np.stack([mcp, pip, dip.clip(np.radians(-5), np.radians(80))], -1)[m]
        return self

    def fingers(self, states: dict[int, tuple[Range, Range]]) -> _Builder:
        for i, s in states.items():
            self.finger(i, s)
        return self

    def spread_fingers(self, together: np.ndarray) -> _Builder:
        """MCP abduction: spread (index +5..+18, middle -4..4, ring -4..-14, pinky -8..-25
        degrees) or held together (+-4)."""
        spread = np.stack([_u(self.rng, (5, 18), self.n), _u(self.rng, (-4, 4), self.n),
                           _u(self.rng, (-14, -4), self.n), _u(self.rng, (-25, -8), self.n)], -1)
        tight = np.radians(self.rng.uniform(-4, 4, (self.n, 4)))
        self.spread = np.where(together[:, None], tight, spread)
        return self

    def _set_thumb(self, yaw: Range, lift: Range, mcp: Range, ip: Range, mask=None) -> _Builder:
        m = np.ones(self.n, bool) if mask is None else mask
        vals = np.stack([_u(self.rng, r, self.n) for r in (yaw, lift, mcp, ip)], -1)
        self.thumb[m] = vals[m]
        return self

    def thumb_out(self, mask=None) -> _Builder:
        """Thumb extended and abducted, as in an open palm."""
        return self._set_thumb((25, 65), (0, 40), (0, 25), (-10, 25), mask)

    def thumb_beside(self, mask=None) -> _Builder:
        """Thumb along the side of the index finger, bent so its tip rests on the index."""
        return self._set_thumb((0, 18), (5, 35), (20, 50), (25, 65), mask)

    def thumb_tucked(self, mask=None) -> _Builder:
        """Thumb across the palm / over the curled fingers."""
        return self._set_thumb((5, 30), (35, 75), (20, 55), (15, 65), mask)

    def thumb_relaxed(self, mask=None) -> _Builder:
        """A loose thumb a little away from the index (still well short of an L)."""
        return self._set_thumb((15, 42), (10, 45), (5, 35), (5, 40), mask)

    def thumb_up(self, mask=None) -> _Builder:
        """Thumb straight, sticking out of a fist (thumbs-up, call-me)."""
        return self._set_thumb((0, 40), (0, 45), (-5, 15), (-10, 15), mask)

    def thumb_l(self, mask=None) -> _Builder:
        """Thumb straight and abducted at right angles to the index (L shape, gun)."""
        return self._set_thumb((60, 90), (0, 35), (-5, 15), (-10, 20), mask)

    def pose(self) -> HandPose:
        return HandPose(spread=self.spread, flex=self.flex, thumb_yaw=self.thumb[:, 0],
                        thumb_lift=self.thumb[:, 1], thumb_flex=self.thumb[:, 2:])


def _choice(rng: np.random.Generator, n: int, p: list[float]) -> np.ndarray:
    return rng.choice(len(p), size=n, p=np.asarray(p) / np.sum(p))


# -- the three gestures -------------------------------------------------------------------------
def scan(n: int, rng: np.random.Generator) -> HandPose:
    """Open palm: four fingers extended, spread or together; thumb out or alongside."""
    b = _Builder(n, rng).fingers({i: EXTENDED for i in range(4)})
    k = _choice(rng, n, [0.7, 0.3])
    b.thumb_out(k == 0)._set_thumb((8, 25), (0, 25), (0, 20), (-10, 20), k == 1)
    return b.pose()


def _pointing_thumb(b: _Builder, n: int, rng: np.random.Generator) -> _Builder:
    """A pointing hand's thumb: tucked, beside the index, relaxed, or straight and up along the
    hand (at most 35 degrees from the palm's axis: an L's is at least 60)."""
    k = _choice(rng, n, [0.3, 0.25, 0.25, 0.2])
    b.thumb_tucked(k == 0).thumb_beside(k == 1).thumb_relaxed(k == 2)
    return b._set_thumb((0, 35), (0, 40), (-5, 20), (-10, 25), k == 3)


def point(n: int, rng: np.random.Generator) -> HandPose:
    """Index extended, middle/ring/pinky curled; thumb tucked, beside the index or relaxed."""
    b = _Builder(n, rng).fingers({0: EXTENDED, 1: LOOSE_CURL, 2: LOOSE_CURL, 3: LOOSE_CURL})
    b.spread[:, 0] = np.radians(rng.uniform(-8, 12, n))
    k = _choice(rng, n, [0.4, 0.3, 0.3])
    b.thumb_tucked(k == 0).thumb_beside(k == 1).thumb_relaxed(k == 2)
    return b.pose()


def point_loose(n: int, rng: np.random.Generator) -> HandPose:
    """Pointing held loosely: the index a little bent, the other fingers loosely curled, the
    thumb tucked, beside the index, relaxed or up along the hand."""
    b = _Builder(n, rng).fingers({0: POINTING, 1: LOOSER_CURL, 2: LOOSER_CURL, 3: LOOSER_CURL})
    b.spread[:, 0] = np.radians(rng.uniform(-8, 12, n))
    return _pointing_thumb(b, n, rng).pose()


def point_forward(n: int, rng: np.random.Generator) -> HandPose:
    """Pointing with the index bent forward at its knuckle (45-90 degrees) and straight beyond it,
    the palm upright: seen from the side, the index crosses the palm's axis (index to the left
    or right, thumb up)."""
    b = _Builder(n, rng).fingers({0: FORWARD, 1: LOOSER_CURL, 2: LOOSER_CURL, 3: LOOSER_CURL})
    b.spread[:, 0] = np.radians(rng.uniform(-8, 12, n))
    return _pointing_thumb(b, n, rng).pose()


def stop(n: int, rng: np.random.Generator) -> HandPose:
    """Closed fist, thumb over the fingers or beside the index."""
    b = _Builder(n, rng).fingers({i: CURLED for i in range(4)})
    b.spread = np.radians(rng.uniform(-5, 5, (n, 4)))
    k = _choice(rng, n, [0.55, 0.45])
    b.thumb_tucked(k == 0).thumb_beside(k == 1)
    return b.pose()


# -- shapes that are none of the three ----------------------------------------------------------
def _fist_with(extended: dict[int, tuple[Range, Range]], thumb: str, n: int,
               rng: np.random.Generator) -> HandPose:
    b = _Builder(n, rng).fingers({i: CURLED for i in range(4)}).fingers(extended)
    getattr(b, f"thumb_{thumb}")()
    return b.pose()


def thumbs_up(n, rng):
    return _fist_with({}, "up", n, rng)


def victory(n, rng):
    b = _Builder(n, rng).fingers({0: EXTENDED, 1: EXTENDED, 2: CURLED, 3: CURLED})
    together = rng.random(n) < 0.3
    b.spread[:, 0] = np.where(together, np.radians(rng.uniform(-2, 5, n)), np.radians(rng.uniform(8, 20, n)))
    b.spread[:, 1] = np.where(together, np.radians(rng.uniform(-5, 2, n)), np.radians(rng.uniform(-20, -6, n)))
    return b.pose()


def l_shape(n, rng):
    b = _Builder(n, rng).fingers({0: EXTENDED, 1: CURLED, 2: CURLED, 3: CURLED}).thumb_l()
    return b.pose()


def gun(n, rng):
    b = _Builder(n, rng).fingers({0: EXTENDED, 1: EXTENDED, 2: CURLED, 3: CURLED}).thumb_l()
    b.spread[:, :2] = np.radians(rng.uniform(-3, 3, (n, 2)))
    return b.pose()


def half_open(n, rng):
    """A relaxed or clawed hand, every finger half bent."""
    b = _Builder(n, rng)
    for i in range(4):
        b.finger(i, HALF if rng.random() < 0.5 else BENT)
    return b.thumb_relaxed().pose()


def claw(n, rng):
    return _Builder(n, rng).fingers({i: BENT for i in range(4)}).thumb_relaxed().pose()


def pinch(n, rng):
    """Thumb and index tips together (OK sign with the others extended, pinch with them curled)."""
    b = _Builder(n, rng).finger(0, ((25, 55), (35, 70)))
    others = EXTENDED if rng.random() < 0.5 else HALF
    b.fingers({1: others, 2: others, 3: others})
    b._set_thumb((20, 50), (30, 60), (10, 35), (5, 30))
    return b.pose()


def call_me(n, rng):
    b = _Builder(n, rng).fingers({0: CURLED, 1: CURLED, 2: CURLED, 3: EXTENDED}).thumb_l()
    b.spread[:, 3] = np.radians(rng.uniform(-30, -10, n))
    return b.pose()


def three(n, rng):
    """Three fingers up: index-middle-ring (thumb over the pinky) or thumb-index-middle."""
    k = rng.random() < 0.5
    if k:
        return _Builder(n, rng).fingers({0: EXTENDED, 1: EXTENDED, 2: EXTENDED, 3: CURLED}).pose()
    return _Builder(n, rng).fingers({0: EXTENDED, 1: EXTENDED, 2: CURLED, 3: CURLED}).thumb_out().pose()


def rock(n, rng):
    return _fist_with({0: EXTENDED, 3: EXTENDED}, "tucked", n, rng)


def middle_only(n, rng):
    return _fist_with({1: EXTENDED}, "tucked", n, rng)


def pinky_only(n, rng):
    return _fist_with({3: EXTENDED}, "tucked", n, rng)


#: label -> list of (family, weight within the label).
FAMILIES: dict[str, list[tuple[Callable[[int, np.random.Generator], HandPose], float]]] = {
    "scan": [(scan, 1.0)],
    "point": [(point, 1.0), (point_loose, 0.6), (point_forward, 0.6)],
    "stop": [(stop, 1.0)],
    "none": [(thumbs_up, 2.0), (victory, 1.5), (l_shape, 1.5), (half_open, 1.5), (claw, 1.0),
             (pinch, 1.5), (call_me, 1.0), (three, 1.0), (rock, 1.0), (gun, 0.7),
             (middle_only, 0.5), (pinky_only, 0.5)],
}
