"""Gymnasium's Walker2d physics, minus two costs that never reach a result.

MuJoCo 4 times every stage of every step, two `clock_gettime` calls per stage whether or
not anyone reads `mjData.timer` (about 10 % of a Walker2d step here), and runs constraint
island discovery before every solve (a few % more). Neither touches the state: the timers
only fill `mjData.timer`, and a model of one kinematic tree has at most one island, the
whole constraint problem, so the solver does the same arithmetic without the discovery.
The batched evaluator runs its physics this way (`lean_physics`); the bit-exactness tests compare it with
gymnasium's own, untouched configuration, so a MuJoCo for which this stops holding fails
them (bench/RESULTS.md has the measured gain).
"""
from __future__ import annotations

import copy
import ctypes

import mujoco
import numba

_TIME_SIGNATURE = ctypes.CFUNCTYPE(ctypes.c_double)
_installed: list = []    # keeps the installed callback alive while MuJoCo may call it


@numba.cfunc(numba.types.float64())
def _no_time():
    return 0.0


def silence_timers() -> bool:
    """Make MuJoCo's stage timers free in this process: a native callback returning 0
    instead of the clock (no Python, no GIL, so Batch's threads call it freely).
    `mjcb_time` is process-wide, so one already installed (a profiler's) is left alone.
    True when the timers are silenced by this call or an earlier one."""
    if _installed:
        return True
    if mujoco.get_mjcb_time() is not None:
        return False
    callback = _TIME_SIGNATURE(_no_time.address)
    mujoco.set_mjcb_time(callback)
    _installed.append(callback)
    return True


def lean_model(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of `model` without island discovery when it cannot split the problem (one
    kinematic tree: the walker hangs from the world by its root joints); else a plain
    copy, since islands of several trees are solved separately, with other arithmetic."""
    lean = copy.copy(model)
    if model.ntree == 1:
        lean.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    return lean


def lean_physics(model: mujoco.MjModel) -> mujoco.MjModel:
    """Both at once, as the batched evaluator needs them: the timers silenced in this
    process and the lean copy of `model` to step."""
    silence_timers()
    return lean_model(model)
