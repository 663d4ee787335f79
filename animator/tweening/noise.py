"""Smooth, deterministic noise for tracks (camera shake, wobble).

n(t) is one-dimensional gradient noise (Perlin's) on the storyboard's clock: lattice
points every 1 / frequency seconds, each with a gradient in [-1, 1] taken from an
integer hash of (lattice index, seed, channel, octave), blended with Perlin's quintic
fade 6x^5 - 15x^4 + 10x^3. So n is C2 in time (C1 is what the contract asks), zero
slope nowhere in particular, and |n| <= 1: one octave is at most 1/2 before the factor
2 applied here, and octaves (each at twice the frequency and half the weight of the
one before) are averaged with their weights. Each channel and octave also starts its
lattice at a hashed phase, so the channels' zeros do not line up.

Everything is integer hashing (uint64, wrapping) and float64 arithmetic on numpy
arrays: the same numbers on every machine, in every process, for any batch of times.
No random generator, no global state.
"""
from __future__ import annotations

import numpy as np

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MASK = (1 << 64) - 1


def _mix(x: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser: a bijection on uint64 that scrambles every bit."""
    x = x ^ (x >> np.uint64(30))
    x = x * _M1
    x = x ^ (x >> np.uint64(27))
    x = x * _M2
    return x ^ (x >> np.uint64(31))


def _key(seed: int, channel: int, octave: int) -> np.ndarray:
    """One uint64 per (seed, channel, octave)."""
    words = [int(seed) & _MASK, 0x6E6F697365 + channel, 0x6F6374 + octave]
    x = np.zeros(1, dtype=np.uint64)
    for word in words:
        x = _mix(x ^ np.array([word], dtype=np.uint64) + _GOLDEN)
    return x


def _unit(h: np.ndarray) -> np.ndarray:
    """uint64 -> float64 in [0, 1) from the top 53 bits."""
    return (h >> np.uint64(11)).astype(np.float64) * (1.0 / (1 << 53))


# (seed, channels, octave) -> the channels' keys (1, channels) and lattice phases
# (channels,): hashed once, not at every call (a track is sampled at every frame)
_KEYS: dict[tuple[int, int, int], tuple[np.ndarray, np.ndarray]] = {}


def _keys(seed: int, channels: int, octave: int) -> tuple[np.ndarray, np.ndarray]:
    found = _KEYS.get((seed, channels, octave))
    if found is None:
        keys = np.concatenate([_key(seed, c, octave) for c in range(channels)])
        phases = _unit(_mix(keys ^ _GOLDEN))  # each channel's own phase
        found = keys[None, :], phases
        if len(_KEYS) < 4096:
            _KEYS[(seed, channels, octave)] = found
    return found


def _gradients(index: np.ndarray, key: np.ndarray) -> np.ndarray:
    return 2.0 * _unit(_mix(index.astype(np.int64).view(np.uint64) ^ key)) - 1.0


def _octave(x: np.ndarray, keys: np.ndarray, phases: np.ndarray) -> np.ndarray:
    """One octave of gradient noise at lattice coordinates x (n,), in [-1, 1], for each
    channel's key and phase: (n, channels)."""
    x = x[:, None] + phases  # the channel's own phase
    i0 = np.floor(x)
    f = x - i0
    g0 = _gradients(i0, keys)
    g1 = _gradients(i0 + 1.0, keys)
    s = f * f * f * (f * (f * 6.0 - 15.0) + 10.0)
    return 2.0 * (g0 * f * (1.0 - s) + g1 * (f - 1.0) * s)


def noise(t, channels: int, *, frequency: float = 1.0, seed: int = 0,
          octaves: int = 1) -> np.ndarray:
    """(n, channels) noise in [-1, 1] at times t (seconds), C2 in t."""
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    out = np.zeros((len(t), channels))
    total = 0.0
    for octave in range(octaves):
        weight = 0.5 ** octave
        x = t * (frequency * 2.0 ** octave)
        out += weight * _octave(x, *_keys(int(seed), channels, octave))
        total += weight
    return out / total
