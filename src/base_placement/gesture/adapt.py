"""Refining a gesture model with a few dozen rows of one user's own hand shapes.

:func:`adapt` continues the training of a model (the shipped one, by default) from its weights:
the user's rows, augmented (:mod:`base_placement.gesture.augment`) into :data:`USER_COPIES` copies,
are trained together with *rehearsal* rows, the kind of data the model was made from (generated
hands and, when ``shared/`` is there, the real dev recordings; :func:`default_rehearsal`), so that
what the model knew of other people's hands is kept while it learns this user's. The user's rows
together carry :data:`USER_SHARE` of the training weight. The model keeps its labels, layer sizes,
feature standardisation and threshold, so the result goes wherever the shipped model goes
(``--model`` of the CLI, the demo and the ROS nodes).

Landmarks are (N, 21, 2), u right, v down, pixels or keypoint-CSV coordinates alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from base_placement.core.errors import InvalidInputError
from base_placement.gesture.augment import augment
from base_placement.gesture.features import features
from base_placement.gesture.keypoint_csv import Recordings
from base_placement.gesture.mlp import GestureClassifier
from base_placement.gesture.train import fit_features, label_indices, synthetic_features

USER_COPIES = 20        # augmented copies of every user row
USER_SHARE = 0.5        # the user's rows' share of the training weight
EPOCHS = 10             # passes over user + rehearsal rows
LEARNING_RATE = 3e-4    # Adam step (the shipped model was trained at 1e-3)
REHEARSAL_SYNTHETIC = 2500  # generated hands per label rehearsed
SEED = 0


@dataclass(frozen=True, eq=False)
class Rehearsal:
    """Rows rehearsed while adapting: features (N, N_FEATURES) and label indices (N,) into
    ``labels``, and what they are (for the report)."""

    x: np.ndarray
    y: np.ndarray
    labels: tuple[str, ...]
    description: str


def rehearsal_rows(labels: tuple[str, ...], recordings: Recordings | None, *, seed: int = SEED,
                   n_synthetic: int = REHEARSAL_SYNTHETIC) -> Rehearsal:
    """Generated hands (``n_synthetic`` per label) plus one augmented copy of every recorded row
    (when ``recordings`` are given), labelled by index into ``labels`` (the model's)."""
    xs, ys = synthetic_features(n_synthetic, seed + 104_729)
    from base_placement.gesture.poses import LABELS

    if tuple(labels) != LABELS:
        raise InvalidInputError(f"rehearsal needs a model with the shipped labels {', '.join(LABELS)}, "
                                f"not {', '.join(labels)}")
    what = f"{len(ys)} generated hands"
    if recordings is not None and len(recordings):
        rng = np.random.default_rng(seed + 15_485_863)
        xr = features(augment(recordings.landmarks, 1, rng))
        xs = np.concatenate([xs, xr])
        ys = np.concatenate([ys, label_indices(recordings.labels, tuple(labels))])
        what += f" + {len(recordings)} recorded rows"
    return Rehearsal(xs, ys, tuple(labels), what)


def default_rehearsal(labels: tuple[str, ...], *, seed: int = SEED) -> Rehearsal:
    """:func:`rehearsal_rows` with the real dev recordings when they are beside the repository
    (:func:`~base_placement.gesture.train.default_recordings_path`), generated hands alone otherwise."""
    from base_placement.gesture.train import default_recordings_path, load_recordings

    rec = load_recordings() if default_recordings_path().is_file() else None
    return rehearsal_rows(labels, rec, seed=seed)


def adapt(model: GestureClassifier, landmarks: np.ndarray, labels: np.ndarray, rehearsal: Rehearsal, *,
          seed: int = SEED, epochs: int = EPOCHS, user_share: float = USER_SHARE) -> GestureClassifier:
    """``model`` refined on a user's ``landmarks`` (N, 21, 2) with label indices ``labels`` (N,)
    into ``model.labels``, rehearsing ``rehearsal``; deterministic for ``seed``."""
    y = np.asarray(labels, dtype=int)
    if len(y) == 0 or len(y) != len(landmarks):
        raise InvalidInputError("adapting needs at least one labelled row")
    if rehearsal.labels != model.labels:
        raise InvalidInputError("the rehearsal rows are labelled for another model")
    if not 0.0 < user_share < 1.0:
        raise InvalidInputError(f"the user's share must be in (0, 1), got {user_share}")
    rng = np.random.default_rng(seed)
    xu = features(augment(np.asarray(landmarks, float), USER_COPIES, rng))
    yu = np.tile(y, USER_COPIES)
    x = np.concatenate([xu, rehearsal.x])
    yy = np.concatenate([yu, rehearsal.y])
    n_u, n_r = len(yu), len(rehearsal.y)
    w = np.concatenate([np.full(n_u, user_share / n_u), np.full(n_r, (1.0 - user_share) / n_r)])
    return fit_features(x, yy, model.labels, seed=seed, threshold=model.threshold, max_iter=epochs,
                        sample_weight=w * len(w), init=model, learning_rate=LEARNING_RATE)


def pick_rows(labels: np.ndarray, per_class: int) -> np.ndarray:
    """Mask (N,) of ``per_class`` rows of each class, spread evenly over that class's rows in
    file (recording) order; a class with fewer rows gives them all."""
    y = np.asarray(labels)
    mask = np.zeros(len(y), bool)
    for c in np.unique(y):
        idx = np.flatnonzero(y == c)
        take = idx if len(idx) <= per_class else idx[np.linspace(0, len(idx) - 1, per_class).round().astype(int)]
        mask[take] = True
    return mask
