"""numpy's default_rng(seed).uniform in numba, for the batched rollout's episode starts.

gymnasium's reset(seed=s) draws the reset noise from np.random.default_rng(s), i.e.
Generator(PCG64(SeedSequence(s))) (seeds.initial_state). Building those three objects costs
about 10 us, a sizeable part of what starting a short episode costs, so `reset_noise`
computes the same draws in a compiled function: numpy's SeedSequence mixing and PCG64
(XSL-RR output of a 128-bit LCG) as numpy's sources define them, on 32- and 64-bit halves.
Tested equal to numpy, bit for bit, on thousands of seeds (test_seeds.py).
"""
from __future__ import annotations

import numba
import numpy as np

# numpy/random/bit_generator.pyx (SeedSequence) and numpy/random/src/pcg64 constants
_U32 = np.uint64(0xFFFFFFFF)
_INIT_A, _MULT_A = np.uint64(0x43B0D7E5), np.uint64(0x931E8875)
_INIT_B, _MULT_B = np.uint64(0x8B51F9DD), np.uint64(0x58F38DED)
_MIX_L, _MIX_R = np.uint64(0xCA01F9DD), np.uint64(0x4973F715)
_PCG_MULT_HI, _PCG_MULT_LO = np.uint64(2549297995355413924), np.uint64(4865540595714422341)
_S16, _S32, _S58, _S63, _S11 = (np.uint64(n) for n in (16, 32, 58, 63, 11))
_ONE, _ZERO, _SIXTY_THREE = np.uint64(1), np.uint64(0), np.uint64(63)


@numba.njit(cache=True)
def _mul64(a, b):
    """The 128-bit product of two uint64, as (high, low)."""
    a0, a1, b0, b1 = a & _U32, a >> _S32, b & _U32, b >> _S32
    p00, p01, p10 = a0 * b0, a0 * b1, a1 * b0
    mid = (p00 >> _S32) + (p01 & _U32) + (p10 & _U32)
    return a1 * b1 + (p01 >> _S32) + (p10 >> _S32) + (mid >> _S32), (mid << _S32) | (p00 & _U32)


@numba.njit(cache=True)
def _pcg_step(hi, lo, inc_hi, inc_lo):
    """state * multiplier + increment, mod 2**128."""
    p_hi, p_lo = _mul64(lo, _PCG_MULT_LO)
    p_hi += hi * _PCG_MULT_LO + lo * _PCG_MULT_HI
    lo = p_lo + inc_lo
    return p_hi + inc_hi + (_ONE if lo < p_lo else _ZERO), lo


@numba.njit(cache=True)
def _hashmix(value, hash_const):
    value = (value ^ hash_const) & _U32
    hash_const = (hash_const * _MULT_A) & _U32
    value = (value * hash_const) & _U32
    return value ^ (value >> _S16), hash_const


@numba.njit(cache=True)
def _mix(x, y):
    result = (_MIX_L * x - _MIX_R * y) & _U32
    return result ^ (result >> _S16)


@numba.njit(cache=True)
def reset_noise(seed, low, high, out):
    """out[:] = np.random.default_rng(seed).uniform(low, high, len(out)), bit for bit,
    for a uint64 seed."""
    # SeedSequence(seed).pool: the seed's 32-bit words (one for seeds < 2**32), hashed
    # into 4 words, then every word mixed into every other.
    pool = np.zeros(4, np.uint64)
    words = 1 if seed >> _S32 == _ZERO else 2
    hash_const = _INIT_A
    for i in range(4):
        entropy = (seed & _U32 if i == 0 else seed >> _S32) if i < words else _ZERO
        pool[i], hash_const = _hashmix(entropy, hash_const)
    for src in range(4):
        for dst in range(4):
            if src != dst:
                hashed, hash_const = _hashmix(pool[src], hash_const)
                pool[dst] = _mix(pool[dst], hashed)
    # generate_state(4, uint64): 8 words from the pool, paired little-endian
    state = np.zeros(4, np.uint64)
    hash_const = _INIT_B
    for i in range(8):
        value = (pool[i % 4] ^ hash_const) & _U32
        hash_const = (hash_const * _MULT_B) & _U32
        value = (value * hash_const) & _U32
        value ^= value >> _S16
        state[i // 2] |= value << (_S32 * np.uint64(i % 2))
    # PCG64(seed=state[0:2], inc=state[2:4]) as pcg_setseq_128_srandom_r seeds it
    inc_hi = (state[2] << _ONE) | (state[3] >> _S63)
    inc_lo = (state[3] << _ONE) | _ONE
    hi, lo = _pcg_step(_ZERO, _ZERO, inc_hi, inc_lo)
    lo_sum = lo + state[1]
    hi, lo = _pcg_step(hi + state[0] + (_ONE if lo_sum < lo else _ZERO), lo_sum,
                       inc_hi, inc_lo)
    span = high - low
    for i in range(out.size):
        hi, lo = _pcg_step(hi, lo, inc_hi, inc_lo)
        x, rot = hi ^ lo, hi >> _S58                       # XSL-RR output
        word = (x >> rot) | (x << ((_SIXTY_THREE + _ONE - rot) & _SIXTY_THREE))
        out[i] = low + span * (np.float64(word >> _S11) * (1.0 / 9007199254740992.0))
