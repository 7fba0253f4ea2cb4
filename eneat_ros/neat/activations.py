"""Activation and aggregation functions, with neat-python's names and definitions.

These scalar functions are the reference semantics of a node. They use the `math` module on
Python floats on purpose: `numpy`'s SIMD transcendental functions differ from `math`'s in the
last bit for a good fraction of inputs, and Walker2d amplifies a one-ulp difference into a
different gait. The batched evaluator in `network.py` reproduces these bit for bit.
"""
from __future__ import annotations

import math
from functools import reduce
from operator import mul


def sigmoid_activation(z: float) -> float:
    z = max(-60.0, min(60.0, 5.0 * z))
    return 1.0 / (1.0 + math.exp(-z))


def tanh_activation(z: float) -> float:
    z = max(-60.0, min(60.0, 2.5 * z))
    return math.tanh(z)


def sin_activation(z: float) -> float:
    z = max(-60.0, min(60.0, 5.0 * z))
    return math.sin(z)


def gauss_activation(z: float) -> float:
    z = max(-3.4, min(3.4, z))
    return math.exp(-5.0 * z ** 2)


def relu_activation(z: float) -> float:
    return z if z > 0.0 else 0.0


def identity_activation(z: float) -> float:
    return z


def clamped_activation(z: float) -> float:
    return max(-1.0, min(1.0, z))


def abs_activation(z: float) -> float:
    return abs(z)


def square_activation(z: float) -> float:
    return z ** 2


def cube_activation(z: float) -> float:
    return z ** 3


ACTIVATIONS = {
    "sigmoid": sigmoid_activation,
    "tanh": tanh_activation,
    "sin": sin_activation,
    "gauss": gauss_activation,
    "relu": relu_activation,
    "identity": identity_activation,
    "clamped": clamped_activation,
    "abs": abs_activation,
    "square": square_activation,
    "cube": cube_activation,
}


def sum_aggregation(x: list[float]) -> float:
    """Sequential left-to-right float64 sum from 0.0 (never pairwise: the order is the format)."""
    total = 0.0
    for v in x:
        total = total + v
    return total


def product_aggregation(x: list[float]) -> float:
    return reduce(mul, x, 1.0)


def max_aggregation(x: list[float]) -> float:
    return max(x) if x else 0.0


def min_aggregation(x: list[float]) -> float:
    return min(x) if x else 0.0


def mean_aggregation(x: list[float]) -> float:
    return sum_aggregation(x) / len(x) if x else 0.0


AGGREGATIONS = {
    "sum": sum_aggregation,
    "product": product_aggregation,
    "max": max_aggregation,
    "min": min_aggregation,
    "mean": mean_aggregation,
}
