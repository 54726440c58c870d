"""Test frames rendered independently of the simulator: a NumPy ray caster for oriented boxes and
vertical cylinders, and a structured-light depth model (axial noise growing with range, lateral
jitter, dropouts, 1 mm quantisation, flying pixels at depth edges). Map frame, metres."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from base_placement.core.camera import CameraIntrinsics, PinholeCamera, look_at, pixel_rays


@dataclass(frozen=True)
class OBox:
    """A box: centre (3,), full size (3,), yaw about z (rad)."""

    centre: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0

    def hit(self, eye: np.ndarray, d: np.ndarray) -> np.ndarray:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        R = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # map -> box frame
        o = R @ (eye - np.asarray(self.centre))
        dl = d @ R.T
        half = np.asarray(self.size) / 2.0
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (-half - o) / dl, (half - o) / dl
        near = np.nanmax(np.minimum(t0, t1), axis=1)
        far = np.nanmin(np.maximum(t0, t1), axis=1)
        return np.where((far >= near) & (near > 1e-6), near, np.inf)

    def extent_across(self, direction: np.ndarray) -> float:
        """Horizontal extent across the unit horizontal ``direction`` (the line of sight)."""
        lat = np.array([-direction[1], direction[0]])
        u = np.array([math.cos(self.yaw), math.sin(self.yaw)])
        v = np.array([-u[1], u[0]])
        return float(self.size[0] * abs(u @ lat) + self.size[1] * abs(v @ lat))


@dataclass(frozen=True)
class Cyl:
    """A vertical cylinder: axis at xy, radius, from z0 to z1."""

    xy: tuple[float, float]
    radius: float
    z0: float
    z1: float

    @property
    def centre(self) -> tuple[float, float, float]:
        return (self.xy[0], self.xy[1], 0.5 * (self.z0 + self.z1))

    def hit(self, eye: np.ndarray, d: np.ndarray) -> np.ndarray:
        o = eye[:2] - np.asarray(self.xy)
        a = d[:, 0] ** 2 + d[:, 1] ** 2
        b = 2 * (o[0] * d[:, 0] + o[1] * d[:, 1])
        c = o @ o - self.radius ** 2
        disc = b * b - 4 * a * c
        with np.errstate(invalid="ignore", divide="ignore"):
            t_side = (-b - np.sqrt(disc)) / (2 * a)
            z = eye[2] + t_side * d[:, 2]
            side = (disc >= 0) & (t_side > 1e-6) & (z >= self.z0) & (z <= self.z1)
            t = np.where(side, t_side, np.inf)
            for zc in (self.z0, self.z1):
                tc = (zc - eye[2]) / d[:, 2]
                p = eye[:2] + tc[:, None] * d[:, :2] - np.asarray(self.xy)
                cap = (tc > 1e-6) & (np.sum(p * p, axis=1) <= self.radius ** 2)
                t = np.where(cap & (tc < t), tc, t)
        return t

    def extent_across(self, direction: np.ndarray) -> float:
        return 2.0 * self.radius


@dataclass(frozen=True)
class Bump:
    """The table top bent up smoothly, as a sensor's distortion does: height ``amplitude`` x
    exp(-r^2 / (2 sigma^2)) above the plane z = ``z0`` around ``xy`` (cut where under 0.5 mm)."""

    xy: tuple[float, float]
    amplitude: float
    sigma: float
    z0: float

    def _lift(self, p: np.ndarray) -> np.ndarray:
        r2 = np.sum((p - np.asarray(self.xy)) ** 2, axis=1)
        return self.amplitude * np.exp(-r2 / (2 * self.sigma ** 2))

    def hit(self, eye: np.ndarray, d: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (self.z0 - eye[2]) / d[:, 2]
            for _ in range(8):  # fixed point: the ray meets the raised surface
                lift = self._lift(eye[:2] + t[:, None] * d[:, :2])
                t = (self.z0 + lift - eye[2]) / d[:, 2]
            ok = (t > 1e-6) & (d[:, 2] < 0) & (self._lift(eye[:2] + t[:, None] * d[:, :2]) > 0.0005)
        return np.where(ok, t, np.inf)


@dataclass
class Frame:
    """An RGB-D frame as a camera hands it over (:class:`~base_placement.observation.Frame`), with
    the simulated ``time`` (s) it was taken at."""

    rgb: np.ndarray
    depth: np.ndarray
    intrinsics: object
    T_map_camera: np.ndarray
    time: float = 0.0


def render(shapes, camera: PinholeCamera) -> np.ndarray:
    """Perfect depth (H, W) metres along the optical axis; 0 where nothing is hit."""
    dirs, axis = pixel_rays(camera.intrinsics, camera.T_map_camera)
    eye = camera.position
    t = np.full(len(dirs), np.inf)
    for shape in shapes:  # a loop over a few primitives, vectorised over rays
        t = np.minimum(t, shape.hit(eye, dirs))
    return np.where(np.isfinite(t), t * axis, 0.0).reshape(camera.shape)


def sensor(depth: np.ndarray, rng: np.random.Generator, *, dropout: float = 0.03,
           flying: float = 0.5, scale: float = 1.0) -> np.ndarray:
    """A structured-light sensor's view of perfect ``depth``: sigma_z = 1.2 mm + 1.9 mm (z - 0.4)^2
    (times ``scale``), ~0.8 px lateral jitter, ``dropout`` random holes, a ``flying`` share of the
    pixels at depth edges replaced by a mix of the two sides, 1 mm quantisation."""
    z = depth.astype(np.float64).copy()
    valid = z > 0
    # lateral jitter: sample the depth at a shifted pixel
    h, w = z.shape
    v, u = np.mgrid[0:h, 0:w]
    du = np.clip(np.rint(u + rng.normal(0, 0.8, z.shape)), 0, w - 1).astype(int)
    dv = np.clip(np.rint(v + rng.normal(0, 0.8, z.shape)), 0, h - 1).astype(int)
    z = z[dv, du]
    valid = valid[dv, du]
    # flying pixels: where a horizontal neighbour is far away, mix the two depths
    right = np.roll(z, -1, axis=1)
    edge = valid & (np.roll(valid, -1, axis=1)) & (np.abs(z - right) > 0.05)
    fly = edge & (rng.random(z.shape) < flying)
    mix = rng.random(z.shape)
    z = np.where(fly, mix * z + (1 - mix) * right, z)
    sigma = scale * (0.0012 + 0.0019 * (z - 0.4) ** 2)
    z = z + rng.normal(size=z.shape) * sigma
    z[rng.random(z.shape) < dropout] = 0.0
    z[~valid] = 0.0
    return (np.rint(z * 1000.0) / 1000.0).astype(np.float32)


def camera_at(eye, target, width: int = 640, height: int = 480, fovy_deg: float = 45.0) -> PinholeCamera:
    return PinholeCamera(CameraIntrinsics.from_fovy(width, height, math.radians(fovy_deg)),
                         look_at(np.asarray(eye, float), np.asarray(target, float)))


def room(table_yaw: float = 0.0, table_height: float = 0.74, table_centre=(0.0, 0.0),
         table_size=(0.8, 1.4)) -> list:
    """Floor, two walls and a rotated table (top 3 cm thick, four legs)."""
    cx, cy = table_centre
    shapes = [OBox((0.0, 0.0, -0.05), (10.0, 10.0, 0.1)),
              OBox((0.0, 3.0, 1.25), (10.0, 0.1, 2.5)), OBox((3.0, 0.0, 1.25), (0.1, 10.0, 2.5)),
              OBox((cx, cy, table_height - 0.015), (*table_size, 0.03), table_yaw)]
    c, s = math.cos(table_yaw), math.sin(table_yaw)
    for sx in (-1, 1):
        for sy in (-1, 1):
            lx, ly = sx * (table_size[0] / 2 - 0.06), sy * (table_size[1] / 2 - 0.06)
            shapes.append(OBox((cx + c * lx - s * ly, cy + s * lx + c * ly, (table_height - 0.03) / 2),
                               (0.05, 0.05, table_height - 0.03), table_yaw))
    return shapes
