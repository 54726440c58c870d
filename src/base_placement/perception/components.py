"""Connected components, without SciPy's graph and image modules (whose import alone costs a
``detect`` run 0.2 s): of a small graph over parts (union-find), and of an image grid whose
neighbour links are given per pixel pair (OpenCV's labelling on a grid with the links as pixels).
"""

from __future__ import annotations

import numpy as np


def graph_components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Component index (n,) of every node of the undirected graph with edges ``a[i] - b[i]``,
    numbered 0.. in order of each component's smallest node. For graphs over parts (tens to a
    few hundred nodes): union-find with path halving, a loop over the edges."""
    parent = list(range(n))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for x, y in zip(np.asarray(a, dtype=np.int64).tolist(), np.asarray(b, dtype=np.int64).tolist()):
        rx, ry = find(x), find(y)
        if rx != ry:
            parent[max(rx, ry)] = min(rx, ry)
    roots = np.array([find(x) for x in range(n)], dtype=np.int64)
    return np.unique(roots, return_inverse=True)[1].reshape(-1)


def dense_labels(labels: np.ndarray) -> np.ndarray:
    """Non-negative integer ``labels`` (N,) renumbered 0, 1, ... in increasing order of value (what
    ``np.unique(labels, return_inverse=True)[1]`` gives), in linear time: a count per value, not
    a sort."""
    labels = np.asarray(labels, dtype=np.int64).reshape(-1)
    if len(labels) == 0:
        return labels
    present = np.bincount(labels) > 0
    return (np.cumsum(present) - 1)[labels]


def grid_components(nodes: np.ndarray, right: np.ndarray, down: np.ndarray) -> np.ndarray:
    """Labels (H, W) int32 of the 4-connected components of the ``nodes`` (H, W) bool, where a
    node joins its right neighbour when ``right`` (H, W) is set at it and its lower one when
    ``down`` is (0 = no node, components from 1). The grid is drawn at twice the resolution with
    each link as the pixel between its two nodes, and labelled by OpenCV."""
    import cv2

    h, w = nodes.shape
    big = np.zeros((2 * h - 1, 2 * w - 1), dtype=np.uint8)
    big[::2, ::2] = nodes
    big[::2, 1::2] = (right & nodes)[:, :-1] & nodes[:, 1:]
    big[1::2, ::2] = (down & nodes)[:-1, :] & nodes[1:, :]
    _, labels = cv2.connectedComponents(big, connectivity=4)
    return labels[::2, ::2]
