"""Noise on tracks: bounded by its amplitude, C1 in time (finite differences), the same
numbers in another process (spawned, as the farm's and Dask's workers are), different
per seed and channel, and usable on a property with no keys."""
from __future__ import annotations

import multiprocessing
import pickle

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import animator
from animator.errors import StoryboardError
from animator.storyboard.loader import loads
from animator.tweening.noise import noise

T = np.linspace(-3.0, 40.0, 20001)


@pytest.mark.parametrize("octaves", [1, 2, 5])
@pytest.mark.parametrize("seed", [0, 7, 2**40])
def test_bounded_by_one_and_using_most_of_it(octaves, seed):
    n = noise(T, 3, frequency=1.7, seed=seed, octaves=octaves)
    assert np.abs(n).max() <= 1.0
    assert np.abs(n).max() > 0.25  # it moves
    assert abs(float(n.mean())) < 0.15  # about its value


@settings(max_examples=200, deadline=None)
@given(t=st.floats(-1e4, 1e4), seed=st.integers(0, 2**63), octaves=st.integers(1, 8))
def test_never_beyond_one_anywhere(t, seed, octaves):
    assert abs(noise([t], 1, frequency=3.1, seed=seed, octaves=octaves)[0, 0]) <= 1.0


@pytest.mark.parametrize("octaves", [1, 3])
def test_c1_first_differences_have_no_jumps(octaves):
    """C1: the finite-difference slope changes by O(h) from sample to sample, lattice
    points included (a kink would show as a jump of O(1))."""
    frequency = 2.0
    h = 1e-4
    t = np.arange(0.0, 6.0, h)
    n = noise(t, 2, frequency=frequency, seed=3, octaves=octaves)
    slope = np.diff(n, axis=0) / h
    top = np.abs(slope).max()
    assert top > 0.5
    # the slope's own steps are bounded by |n''| h: C1 (a corner would step by ~slope)
    assert np.abs(np.diff(slope, axis=0)).max() < 30 * frequency ** 2 * 2 ** octaves * h
    lattice = np.round(t * frequency) == t * frequency  # no corner at lattice points either
    assert lattice.sum() > 5


def test_seeds_and_channels_differ():
    a = noise(T, 3, seed=1)
    b = noise(T, 3, seed=2)
    assert np.abs(a - b).max() > 0.5
    assert np.abs(a[:, 0] - a[:, 1]).max() > 0.5 and np.abs(a[:, 1] - a[:, 2]).max() > 0.5
    np.testing.assert_array_equal(a, noise(T, 3, seed=1))
    # a batch is the same numbers as the times one by one
    one_by_one = np.array([noise([t], 3, seed=1)[0] for t in T[::997]])
    np.testing.assert_array_equal(one_by_one, a[::997])


def test_the_same_numbers_as_recorded():
    """The contract's noise is a fixed function of (t, seed, channel, octave): these
    values were taken from the first implementation (a channel and an octave at a
    time); a faster one must give them to the bit, or every storyboard with noise would
    move."""
    got = noise([0.0, 0.37, 1.5, 10.25, -3.2], 3, frequency=2.0, seed=7, octaves=3)
    assert got.tolist() == [
        [0.15219820037694223, -0.04159589251156072, 0.051378487375754026],
        [-0.00444752433239924, -0.03560669893066318, -0.009858089368873542],
        [0.003134835955022282, 0.15041159253518538, 0.281398998088461],
        [-0.06741004635468492, 0.2546958178460616, 0.06893408912923114],
        [-0.3385950625830511, 0.2465779332444667, 0.05688914023511881]]
    got = noise([0.5, 2.75], 2, frequency=0.5, seed=2**63 + 5, octaves=1)
    assert got.tolist() == [[-0.6417829123778069, 0.03985576334167801],
                            [0.47515223618847835, 0.26917874523146407]]


def _worker_samples(payload: bytes) -> bytes:
    timeline = pickle.loads(payload)
    return pickle.dumps(timeline.sample("camera.position", np.linspace(0, 4, 241)))


SHAKY = """
output: {fps: 30}
camera:
  position: [0, 1, 6]
  tracks:
    position: {noise: {amplitude: [0.1, 0.05, 0], frequency: 3, seed: 4, octaves: 2}}
objects:
  ball: {mesh: box}
keyframes:
  - at: 4s
"""


def test_identical_in_a_spawned_worker():
    timeline = animator.timeline(loads(SHAKY, "shake.yaml"))
    here = timeline.sample("camera.position", np.linspace(0, 4, 241))
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        there = pickle.loads(pool.apply(_worker_samples, (pickle.dumps(timeline),)))
    np.testing.assert_array_equal(here, there)


def test_on_a_property_with_no_keys_about_its_defined_value():
    timeline = animator.timeline(loads(SHAKY, "shake.yaml"))
    assert "camera.position" in timeline.tracks  # noise alone makes a track
    p = timeline.sample("camera.position", np.linspace(0, 4, 2001))
    offset = p - [0, 1, 6]
    assert np.abs(offset[:, 0]).max() <= 0.1 and np.abs(offset[:, 0]).max() > 0.03
    assert np.abs(offset[:, 1]).max() <= 0.05
    np.testing.assert_array_equal(offset[:, 2], 0)  # amplitude 0 in z
    state = timeline.at(1.5)  # the renderer sees it
    np.testing.assert_allclose(state.camera.position, timeline.value("camera.position", 1.5))


def test_noise_on_keys_and_physics_bounds():
    tl = animator.timeline(loads("""
lights:
  sun:
    type: directional
    intensity: 0.05
    tracks: {intensity: {noise: {amplitude: 1, frequency: 4}}}
objects:
  ball: {mesh: box, tracks: {position: {noise: {amplitude: 0.5, seed: 9}}}}
keyframes:
  - at: 2s
    ball: {position: [2, 0, 0]}
""", "n.yaml"))
    intensity = tl.sample("sun.intensity", np.linspace(0, 2, 801))
    assert intensity.min() == 0.0 and intensity.max() > 0.3  # kept at 0 or above
    x = tl.sample("ball.position", [0.0, 1.0, 2.0])[:, 0]
    base = [0.0, 1.0, 2.0]
    assert np.all(np.abs(x - base) <= 0.5) and np.any(np.abs(x - base) > 1e-3)


@pytest.mark.parametrize("frequency", ["1e308", "1001"])
def test_a_frequency_past_the_highest_frame_rate_is_refused_at_its_line(frequency):
    # 1e308 overflowed to NaN noise: numpy's warnings, a NaN camera, a still's traceback
    with pytest.raises(StoryboardError) as info:
        loads("objects:\n  ball: {mesh: box, tracks: {position: {noise: {amplitude: 1, "
              f"frequency: {frequency}}}}}}}}}\n", "n.yaml")
    assert str(info.value) == (
        f"n.yaml:2:74: object 'ball' tracks.position noise frequency (per second) must be "
        f"in (0, 1000], got {frequency}")

