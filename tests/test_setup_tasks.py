"""The set-up kernels (raster.setup_faces, fill_bins, setup_depth) run as tasks on
every thread or on one: the same pictures either way, chunk by chunk."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from animator.render import frame as frame_module
from animator.render import render, render_buffers
from builders import camera, directional, frame, material, obj, spot_light


def _scene(shading: str, shadows: bool):
    ball = obj(trimesh.creation.icosphere(subdivisions=4, radius=0.8),
               material(shading, color=(0.9, 0.5, 0.3), specular=0.4, shininess=20.0))
    floor = obj(trimesh.creation.box(extents=(12.0, 0.1, 12.0)),
                material(shading, color=(0.6, 0.7, 0.8)),
                world=np.array([[1, 0, 0, 0], [0, 1, 0, -1.0], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    lights = (directional((1, -1, -1), shadows=shadows),
              spot_light((0.0, 3.0, 1.0), (0, -1, -0.3), outer=40.0, shadows=shadows))
    return frame([ball, floor], size=(160, 120), lights=lights,
                 cam=camera(position=(0, 1.5, 4)), encoding="srgb", antialias=2)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("shadows", [False, True])
def test_one_thread_and_all_threads_draw_the_same_frame(monkeypatch, shading, shadows):
    state = _scene(shading, shadows)
    monkeypatch.setattr(frame_module, "SERIAL_BELOW", 10**9)  # every set-up on one thread
    one = render_buffers(state)
    monkeypatch.setattr(frame_module, "SERIAL_BELOW", 0)  # on every thread
    every = render_buffers(state)
    assert np.array_equal(one.image, every.image)
    assert np.array_equal(one.ids, every.ids)
    assert np.array_equal(one.depth, every.depth)
    # and the frame is a picture: the ball and the floor lit, the background around
    assert len(np.unique(one.ids)) >= 3
    # (the floor passes behind the camera: some of its faces are clipped pieces)
    assert (one.face_of != np.arange(len(one.face_of))).any()
    assert one.image.std() > 10
