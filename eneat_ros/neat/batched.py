"""Many networks evaluated at once by a compiled kernel, bit-identical to the reference
`network.FeedForwardNetwork`.

The kernel computes every node as FeedForwardNetwork does, on float64 scalars in the same
order, with Python's comparisons for the clipping (NaN gives the upper bound, as
`max(lo, min(hi, nan))` does). numba's math.exp/tanh/sin are the C library's, as Python's
are. `**` is not: numba and LLVM turn z ** 2 and pow(z, 2.0) into multiplications, which
round differently from the C library's pow that Python's float ** calls, so the kernel
calls glibc's pow under its other name, powf64, which the compiler does not recognise. A
slot whose square or cube overflows (where Python raises OverflowError) reports it instead
of raising.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from .genome import GenomeError
from .network import ACTIVATION_CODES, AGGREGATION_CODES, CompiledNetwork

__all__ = ["BatchedNetworks", "evaluate_slot"]

_pow = numba.types.ExternalFunction("powf64", numba.float64(numba.float64, numba.float64))

(_CLAMPED, _IDENTITY, _SIGMOID, _TANH, _SIN, _GAUSS, _RELU, _ABS, _SQUARE, _CUBE) = (
    ACTIVATION_CODES.index(name) for name in ("clamped", "identity", "sigmoid", "tanh", "sin",
                                              "gauss", "relu", "abs", "square", "cube"))
_SUM, _PRODUCT, _MAX, _MIN, _MEAN = (AGGREGATION_CODES.index(name) for name in
                                     ("sum", "product", "max", "min", "mean"))


@numba.njit(cache=True)
def _clip(z, lo, hi):
    z = z if z < hi else hi
    return z if z > lo else lo


@numba.njit(cache=True)
def _activation(code, z):
    """(value, overflowed)."""
    if code == _CLAMPED:
        return _clip(z, -1.0, 1.0), False
    if code == _IDENTITY:
        return z, False
    if code == _SIGMOID:
        return 1.0 / (1.0 + math.exp(-_clip(5.0 * z, -60.0, 60.0))), False
    if code == _TANH:
        return math.tanh(_clip(2.5 * z, -60.0, 60.0)), False
    if code == _SIN:
        return math.sin(_clip(5.0 * z, -60.0, 60.0)), False
    if code == _GAUSS:
        return math.exp(-5.0 * _pow(_clip(z, -3.4, 3.4), 2.0)), False
    if code == _RELU:
        return (z if z > 0.0 else 0.0), False
    if code == _ABS:
        return abs(z), False
    y = _pow(z, 2.0 if code == _SQUARE else 3.0)
    return y, math.isinf(y) and not math.isinf(z)


@numba.njit(cache=True)
def _aggregate(code, ints, floats, values, src, weight, lo, hi):
    """Terms lo..hi-1 (value index ints[src + t], weight floats[weight + t]) as
    activations.py aggregates them: sums from 0.0, the product from 1.0, max/min keep the
    first of equal items and never take a later NaN, empty max/min/mean give 0.0."""
    if code == _SUM or code == _MEAN:
        total = 0.0
        for t in range(lo, hi):
            total = total + floats[weight + t] * values[ints[src + t]]
        if code == _SUM:
            return total
        return total / (hi - lo) if hi > lo else 0.0
    if code == _PRODUCT:
        total = 1.0
        for t in range(lo, hi):
            total = total * (floats[weight + t] * values[ints[src + t]])
        return total
    if hi == lo:
        return 0.0
    best = floats[weight + lo] * values[ints[src + lo]]
    for t in range(lo + 1, hi):
        term = floats[weight + t] * values[ints[src + t]]
        if (term > best) if code == _MAX else (term < best):
            best = term
    return best


@numba.njit(cache=True)
def evaluate_slot(ints, floats, values, num_inputs, out):
    """One slot's network (its rows, laid out as CompiledNetwork's) on the inputs in
    values[:num_inputs]: node values go after them, the outputs into `out`. Returns False
    if an activation overflowed (the outputs are then NaN). An empty slot outputs 0.0."""
    n, terms = ints[0], ints[1]
    if n == 0:
        out[:] = 0.0
        return True
    act, agg, first = 2, 2 + n, 2 + 2 * n
    src, outputs = first + n + 1, first + n + 1 + terms
    ok = True
    for j in range(n):
        z = _aggregate(ints[agg + j], ints, floats, values, src, 2 * n,
                       ints[first + j], ints[first + j + 1])
        value, overflowed = _activation(ints[act + j], floats[j] + floats[n + j] * z)
        ok = ok and not overflowed
        values[num_inputs + j] = value
    for o in range(out.size):
        out[o] = values[ints[outputs + o]] if ok else math.nan
    return ok


@numba.njit(cache=True, nogil=True)
def _activate(ints, floats, values, inputs, out, overflow):
    nin = inputs.shape[1]
    for k in range(inputs.shape[0]):
        values[k, :nin] = inputs[k]
        if not evaluate_slot(ints[k], floats[k], values[k], nin, out[k]):
            overflow[k] = True


class BatchedNetworks:
    """K networks evaluated together, one per slot, bit-identical to FeedForwardNetwork.

    Why this shape: a rollout loads a new network into a slot the moment that slot's
    episode ends (early in evolution, several slots every step), so loading must be cheap
    and touch nothing but that slot, and a step must be one call whatever K is. A slot holds
    its network's two packed rows (CompiledNetwork) that the compiled kernel walks node by
    node; the rows' capacities grow, with headroom, when a network does not fit.
    `evaluate_slot` and `arrays` let a caller fuse the networks into a larger kernel of its
    own (the rollout does: observation, networks and controls in one call).

    `overflow[k]` turns True when an activation overflowed in slot k (`square`/`cube` of a
    huge value, where the scalar code raises OverflowError); that slot's outputs are then
    NaN. Loading a network clears it.
    """

    def __init__(self, slots: int, num_inputs: int, num_outputs: int):
        if slots < 1:
            raise ValueError("slots must be >= 1")
        self.slots, self.num_inputs, self.num_outputs = slots, num_inputs, num_outputs
        self.overflow = np.zeros(slots, bool)
        self._ints = np.zeros((slots, 2), np.int64)      # [0, 0]: an empty slot
        self._floats = np.zeros((slots, 0))
        self._values = np.zeros((slots, num_inputs))

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ints, floats, values), [K, ...] each, row k for `evaluate_slot`; valid until the
        next `set` (which may grow them)."""
        return self._ints, self._floats, self._values

    def set(self, slot: int, net: CompiledNetwork | None) -> None:
        """Load `net` into `slot`; None empties it (its outputs read 0.0)."""
        self.overflow[slot] = False
        if net is None:
            self._ints[slot, :2] = 0
            return
        if net.num_inputs != self.num_inputs or net.num_outputs != self.num_outputs:
            raise GenomeError(f"network {net.key}: {net.num_inputs} inputs and "
                              f"{net.num_outputs} outputs, the batch has {self.num_inputs} "
                              f"and {self.num_outputs}")
        ints, floats = net.ints, net.floats
        self._ints = _room(self._ints, len(ints))
        self._floats = _room(self._floats, len(floats))
        self._values = _room(self._values, self.num_inputs + len(net.node_ids))
        self._ints[slot, :len(ints)] = ints
        self._floats[slot, :len(floats)] = floats

    def activate(self, inputs: np.ndarray) -> np.ndarray:
        """Outputs [K, n_out] of every slot for float64 inputs [K, n_in]."""
        inputs = np.ascontiguousarray(inputs, np.float64)
        if inputs.shape != (self.slots, self.num_inputs):
            raise ValueError(f"inputs of shape {inputs.shape}, expected "
                             f"{(self.slots, self.num_inputs)}")
        out = np.empty((self.slots, self.num_outputs))
        _activate(self._ints, self._floats, self._values, inputs, out, self.overflow)
        return out


def _room(rows: np.ndarray, width: int) -> np.ndarray:
    """`rows`, or a copy with room for `width` columns and half as many again."""
    if width <= rows.shape[1]:
        return rows
    grown = np.zeros((rows.shape[0], width + width // 2), rows.dtype)
    grown[:, :rows.shape[1]] = rows
    return grown
