"""Behavioural diversity of a population: the paper's equation (2).

Each member is a point in behaviour space (Walker2d: the Independent Leg reward and the final
torso x / 7). A member's sparseness S(x) is the mean Euclidean distance to its k nearest
members; the population's diversity is the mean of S over all members. With the paper's
k = population size, every member counts (itself included, at distance 0, as the sum in
equation (2) runs over the whole population).
"""
from __future__ import annotations

import numpy as np


def diversity(behaviours: np.ndarray, k: int = 0) -> float:
    """Mean k-nearest-neighbour distance; k = 0 means the whole population. NaN if empty."""
    points = np.asarray(behaviours, dtype=float)
    if points.ndim != 2 or len(points) == 0:
        return float("nan")
    n = len(points)
    k = n if k <= 0 else min(k, n)
    d = np.sqrt(((points[:, None, :] - points[None, :, :]) ** 2).sum(axis=-1))
    nearest = np.sort(d, axis=1)[:, :k]
    return float(nearest.mean(axis=1).mean())
