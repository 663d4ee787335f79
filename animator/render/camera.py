"""View and projection matrices, and what the other stages need to know of the eye.

Conventions: right-handed, Y up, the camera looks down -Z in view space. Clip space is
OpenGL's (NDC z in [-1, 1], the near plane at -1). Screen pixel (x, y) has row 0 at
the top; NDC x = -1 is the left edge of column 0, NDC y = +1 the top edge of row 0.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from animator.scene.state import CameraState

# Up used when camera.up is parallel to the view direction (the storyboard's rule).
FALLBACK_UP = np.array([0.0, 0.0, -1.0])
_PARALLEL_EPS = 1e-9


def _normalize(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 0.0 else v


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross of two 3-vectors (the same products and differences), without its
    general machinery."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _norm(v: np.ndarray) -> float:
    return float(np.linalg.norm(v))


def view_basis(position, target, up) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(right, true up, forward) unit vectors of a look-at camera, in world space."""
    position = np.asarray(position, dtype=np.float64)
    forward = np.asarray(target, dtype=np.float64) - position
    if not _norm(forward) > 0.0:
        forward = np.array([0.0, 0.0, -1.0])  # target at the eye: keep the default view
    forward = _normalize(forward)
    up = np.asarray(up, dtype=np.float64)
    candidates = (up, FALLBACK_UP, np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    for cand in candidates:
        side = _cross(forward, cand)
        norm_c = _norm(cand)
        if norm_c > 0.0 and _norm(side) > _PARALLEL_EPS * norm_c:
            break
    right = _normalize(side)
    true_up = _cross(right, forward)
    return right, true_up, forward


def view_matrix(position, target, up) -> np.ndarray:
    """World -> view (4x4): look-at from `position` to `target`; eye looks down -Z."""
    position = np.asarray(position, dtype=np.float64)
    right, true_up, forward = view_basis(position, target, up)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, true_up, -forward
    m[:3, 3] = -m[:3, :3] @ position
    return m


def perspective_matrix(fov_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL-style perspective projection with vertical field of view `fov_deg`."""
    t = 1.0 / np.tan(np.radians(fov_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = t / aspect
    m[1, 1] = t
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def orthographic_matrix(height: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL-style orthographic projection of a view `height` x `height * aspect`."""
    m = np.eye(4)
    m[0, 0] = 2.0 / (height * aspect)
    m[1, 1] = 2.0 / height
    m[2, 2] = -2.0 / (far - near)
    m[2, 3] = -(far + near) / (far - near)
    return m


def projection_matrix(cam: CameraState, aspect: float) -> np.ndarray:
    if cam.projection == "orthographic":
        return orthographic_matrix(float(cam.height), aspect, float(cam.near), float(cam.far))
    return perspective_matrix(float(cam.fov), aspect, float(cam.near), float(cam.far))


# A line is drawn this fraction of its view depth nearer the eye than it is (perspective),
# or this fraction of the eye-to-target distance (orthographic), so it wins against its
# own faces; hidden-line faces are pushed back by their depth slope as well (raster.py).
LINE_DEPTH_PULL = 2e-3


@dataclass(frozen=True)
class Eye:
    """What the pipeline, the shading and the lines need to know of the camera."""

    view_proj: np.ndarray  # (4, 4) world -> clip
    position: np.ndarray  # (3,) world
    back: np.ndarray  # (3,) unit, reverse view direction (V everywhere when orthographic)
    orthographic: bool
    line_pull_w: float  # subtract line_pull_w / w + line_pull_c from a line's z_ndc
    line_pull_c: float


def eye_for(cam: CameraState, width: int, height: int) -> Eye:
    near, far = float(cam.near), float(cam.far)
    ortho = cam.projection == "orthographic"
    if not 0.0 < near < far < np.inf:
        raise ValueError(f"camera needs 0 < near < far, not near={near}, far={far}")
    if ortho and not float(cam.height) > 0.0:
        raise ValueError(f"orthographic camera needs height > 0, not {cam.height}")
    if not ortho and not 0.0 < float(cam.fov) < 180.0:
        raise ValueError(f"camera fov must lie in (0, 180) degrees, not {cam.fov}")
    aspect = width / height
    position = np.asarray(cam.position, dtype=np.float64)
    right, true_up, forward = view_basis(position, cam.target, cam.up)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = right, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ position
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # checked below
        proj = projection_matrix(cam, aspect)
        view_proj = proj @ view
    if ortho:
        dist = _norm(np.asarray(cam.target, dtype=np.float64) - position)
        pull = LINE_DEPTH_PULL * max(dist, near)
        pull_w, pull_c = 0.0, 2.0 * pull / (far - near)
    else:
        # scaling a view-space point by (1 - eps) towards the eye keeps its pixel and
        # moves z_ndc by -eps * 2 f n / ((f - n) w)
        pull_w, pull_c = LINE_DEPTH_PULL * 2.0 * far * near / (far - near), 0.0
    if not (np.isfinite(view_proj).all() and np.isfinite([pull_w, pull_c]).all()):
        raise ValueError(f"the camera's projection is not finite (fov {cam.fov}, height "
                         f"{cam.height}, near {near}, far {far}, at {list(position)}): "
                         "too extreme to draw")
    return Eye(
        view_proj=np.ascontiguousarray(view_proj),
        position=position,
        back=np.ascontiguousarray(-forward),
        orthographic=ortho,
        line_pull_w=pull_w,
        line_pull_c=pull_c,
    )
