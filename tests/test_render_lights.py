"""Spot lights and emission against their formulas: the glTF cone computed here from a ray
cast, and emission's exact 8-bit values."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from animator.render import render
from builders import camera, directional, frame, material, obj, spot_light
from test_render_shadows import floor_pixels, floor_points, plane

SIZE = (320, 240)
CAM = dict(position=(0.0, 5.0, 3.5), target=(0.0, 0.0, 0.0), fov=55.0)


def gltf_spot(p, n, light, kd, ambient) -> np.ndarray:
    """I of a white surface at points p (normal n) under one spot, by KHR_lights_punctual:
    the cone's s^2 (s linear in the cosine between inner and outer), times the point
    light's falloff here, times N.L."""
    to = p - light.position
    d = np.linalg.norm(to, axis=-1)
    l_dir = to / d[..., None]
    cos_a = l_dir @ (light.direction / np.linalg.norm(light.direction))
    co, ci = np.cos(np.radians(light.outer_angle)), np.cos(np.radians(light.inner_angle))
    s = np.clip((cos_a - co) / (ci - co), 0.0, 1.0)
    k = 1.0 / (1.0 + (d / light.range) ** 2) * s * s
    diffuse = np.maximum(0.0, -(l_dir * n).sum(-1))
    return kd * (ambient + (1 - ambient) * light.intensity * k * diffuse)


@pytest.mark.parametrize("inner, outer", [(15.0, 35.0), (0.0, 45.0), (29.0, 30.0)])
@pytest.mark.parametrize("shading", ["phong", "blinn-phong"])
def test_a_spots_footprint_and_falloff_on_a_plane_are_gltfs(inner, outer, shading):
    light = spot_light((0.4, 2.5, -0.3), (0.3, -1.0, 0.2), inner=inner, outer=outer,
                       range_=4.0, intensity=1.5)
    state = frame([obj(plane(4.0), material(shading, diffuse=0.9))], size=SIZE,
                  lights=[light], cam=camera(**CAM), ambient=0.1)
    img = render(state)[..., 0].astype(int)
    p = floor_points(CAM, SIZE)
    on_floor = floor_pixels(state) & ~np.isnan(p[..., 0])
    expected = np.floor(255 * np.clip(gltf_spot(p, np.array([0.0, 1.0, 0.0]), light, 0.9,
                                                0.1), 0, 1) + 0.5)
    close = np.abs(img - expected) <= 2
    assert close[on_floor].mean() >= 0.98
    lit = expected > round(255 * 0.9 * 0.1) + 2
    assert lit[on_floor].sum() > 2000  # the footprint is there, and not everywhere
    assert (~lit)[on_floor].sum() > 2000


def test_the_cone_is_shared_by_gouraud_and_flat_at_their_points():
    """Gouraud lights the cone at the vertices of a fine grid, flat at face centroids:
    both follow the formula where a face is small."""
    light = spot_light((0.0, 2.0, 0.0), (0.0, -1.0, 0.0), inner=10.0, outer=30.0, range_=5.0)
    p = floor_points(CAM, SIZE)
    for shading in ("gouraud", "flat"):
        state = frame([obj(plane(4.0, cells=96), material(shading, diffuse=1.0))], size=SIZE,
                      lights=[light], cam=camera(**CAM), ambient=0.1)
        img = render(state)[..., 0].astype(int)
        on = floor_pixels(state) & ~np.isnan(p[..., 0])
        expected = np.floor(255 * gltf_spot(p, np.array([0.0, 1.0, 0.0]), light, 1.0, 0.1)
                            + 0.5)
        assert (np.abs(img - expected) <= 4)[on].mean() >= 0.95


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong", "blinn-phong"])
def test_emission_adds_exactly_emission_times_strength(shading):
    """A plane lit straight down: I = kd (ambient + (1 - ambient)) + emission * strength,
    encoding linear: floor(255 I + 1/2) exactly."""
    emission, strength = np.array([0.2, 0.4, 0.1]), 1.1
    mat = material(shading, color=(0.5, 0.25, 0.75), diffuse=0.6, emission=emission,
                   emission_strength=strength)
    state = frame([obj(plane(1.0), mat)], size=(64, 48), lights=[directional((0, -1, 0))],
                  cam=camera(position=(0, 3, 0.001), target=(0, 0, 0)), ambient=0.25)
    img = render(state)
    inside = floor_pixels(state)
    assert inside.sum() > 1000
    lit = np.array([0.5, 0.25, 0.75]) * 0.6 * (0.25 + 0.75)
    want = np.floor(255 * np.clip(lit + emission * strength, 0, 1) + 0.5).astype(int)
    assert (img[inside] == want).all(), (np.unique(img[inside], axis=0), want)
    # alone (no lights, no ambient): the emission itself; it is not lit
    dark = frame([obj(plane(1.0), mat)], size=(64, 48), lights=[],
                 cam=camera(position=(0, 3, 0.001), target=(0, 0, 0)), ambient=0.0)
    want = np.floor(255 * emission * strength + 0.5).astype(int)
    assert (render(dark)[inside] == want).all()


def test_emission_is_unlit_on_a_sphere_facing_away_from_every_light():
    glow = material("phong", color=(1, 1, 1), diffuse=0.8, emission=(0.32, 0.32, 0.32))
    state = frame([obj(trimesh.creation.icosphere(3, 1.0), glow)], size=(64, 48),
                  lights=[directional((0, 0, 1))], ambient=0.0)  # it lights the back
    img = render(state)
    seen = floor_pixels(state)
    assert (img[seen] == 82).all()  # floor(255 * 0.32 + 1/2)
