"""Stagger offsets for the members of a group, as GSAP's stagger distributes a list.

GSAP (gsap.utils.distribute, for a plain list: no grid, no axis, no ease) measures
each member i of n by its distance from an origin: |i + 1/2| for `start`, |i - n + 1/2|
for `end`, |i - (n - 1)/2| for `center` and `edges`, then maps the distances linearly
onto the spread, the nearest member at 0 and the farthest at the whole spread:

    offset_i = spread * (d_i - min d) / (max d - min d)      (0 when all are equal)

The spread is `amount`, or `each` * (n - 1). `edges` turns it round: offset_i =
spread - that, so the ends come first and the middle last. `random` shuffles the
distances of `start` (a permutation of 0, each, 2 each, ...); GSAP shuffles with
Math.random, this with a generator fixed by `seed`, so the same seed always gives the
same order. Offsets are exact Fractions of a second.
"""
from __future__ import annotations

from fractions import Fraction

FROM = ("start", "end", "center", "edges", "random")
_MASK = (1 << 64) - 1


def _splitmix(state: int) -> tuple[int, int]:
    """(next state, 64 random bits): splitmix64, the same on every machine."""
    state = (state + 0x9E3779B97F4A7C15) & _MASK
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return state, z ^ (z >> 31)


def permutation(n: int, seed: int) -> list[int]:
    """0 .. n-1 shuffled as GSAP shuffles (Fisher-Yates from the end), by `seed`."""
    order = list(range(n))
    state = seed & _MASK
    i = n
    while i:
        state, bits = _splitmix(state)
        j = (bits >> 11) * i >> 53  # floor(random * i), random in [0, 1) from 53 bits
        i -= 1
        order[i], order[j] = order[j], order[i]
    return order


def distances(n: int, origin: str) -> list[Fraction]:
    """Each member's distance from where the stagger starts (GSAP's, for a list)."""
    ratio = {"center": Fraction(1, 2), "edges": Fraction(1, 2), "end": Fraction(1)}.get(
        origin, Fraction(0))
    start = n * ratio - Fraction(1, 2)
    return [abs(Fraction(i) - start) for i in range(n)]


def offsets(n: int, *, each: Fraction | None = None, amount: Fraction | None = None,
            origin: str = "start", seed: int = 0) -> list[Fraction]:
    """The stagger offset of each of n members (seconds after the key frame's time)."""
    if origin not in FROM:
        raise ValueError(f"from must be one of {', '.join(FROM)}, not {origin!r}")
    spread = amount if amount is not None else (each or Fraction(0)) * (n - 1)
    d = distances(n, origin)
    if origin == "random":
        d = [d[k] for k in permutation(n, seed)]
    low, high = min(d), max(d)
    shares = [(x - low) / (high - low) if high > low else Fraction(0) for x in d]
    if origin == "edges":
        return [spread - spread * s for s in shares]
    return [spread * s for s in shares]
