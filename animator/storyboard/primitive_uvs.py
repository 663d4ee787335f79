"""The contract's UVs for every primitive, per face corner.

UV space is OpenGL's: (0, 0) is the image's bottom-left corner. What the contract
says ("Textures"), and what it leaves open (written down here and in docs):

    plane      u = x / size_x + 1/2, v = 1/2 - z / size_z (upright seen from above, -Z up)
    box        each face the whole image, upright seen from outside with +Y up; top:
               -Z up seen from above; bottom: +Z up seen from below
    uv_sphere, icosphere
               u = longitude / 360 from -Z through +X (u = atan2(x, -z) / 2 pi),
               v = latitude from the south pole (v = (latitude + 90) / 180)
    capsule    u as the sphere; v the distance from the south pole along the meridian
               (hemisphere, side, hemisphere), over the meridian's length
    cylinder, cone
               sides: u as the sphere, v = (y + height / 2) / height; caps (the faces
               lying flat) planar: the top as the plane is seen from above, the bottom
               upright seen from below with +Z up, the disc filling the image
    torus      u around the ring as the sphere; v around the tube, from the outer
               equator up over the top (v = atan2(y, d - major_radius) / 2 pi, d the
               distance from the axis)

UVs are per face corner, so a vertex on a seam has one UV in the faces on one side and
another on the other side: no face wraps across the seam (each face's corners are
taken on the same side of it, u past 1 where needed), and the render mesh splits the
vertex there (scene/mesh.py). A corner at a pole (on the Y axis) takes the mean u of
its face's other corners. The icosphere's poles are vertices for subdivisions >= 1;
with 0 the Y axis runs through the middle of an edge, whose two faces then span half
the image in u.
"""
from __future__ import annotations

import numpy as np

_ON_AXIS = 1e-12  # x^2 + z^2 below this: on the Y axis (a pole or an apex)
_SNAP = 1e-9  # u or v this close to a whole number is that number


def _snap(t: np.ndarray) -> np.ndarray:
    whole = np.round(t)
    return np.where(np.abs(t - whole) < _SNAP, whole, t)


def _turns(angle: np.ndarray) -> np.ndarray:
    """An angle in radians as a fraction of a turn in [0, 1)."""
    return np.mod(_snap(angle / (2 * np.pi)), 1.0)


def _around(points: np.ndarray) -> np.ndarray:
    """Longitude / 360 from -Z through +X, in [0, 1)."""
    return _turns(np.arctan2(points[..., 0], -points[..., 2]))


def _unwrap(t: np.ndarray, skip: np.ndarray | None = None) -> np.ndarray:
    """Per face (rows of 3 corners), a periodic coordinate in [0, 1) taken on one side
    of its seam: where the corners spread more than half a turn, those below 1/2 move
    up by 1. Corners in `skip` are left out of the decision."""
    t = t.copy()
    use = np.ones_like(t, dtype=bool) if skip is None else ~skip
    high = np.where(use, t, -np.inf).max(axis=1)
    low = np.where(use, t, np.inf).min(axis=1)
    wraps = (high - low) > 0.5
    t[wraps] = np.where(t[wraps] < 0.5, t[wraps] + 1.0, t[wraps])
    return t


def _poles_take_the_mean(u: np.ndarray, pole: np.ndarray) -> np.ndarray:
    """A corner on the axis takes the mean u of its face's other corners."""
    others = np.where(pole, 0.0, u).sum(axis=1) / np.maximum((~pole).sum(axis=1), 1)
    return np.where(pole, others[:, None], u)


def _longitude(corners: np.ndarray) -> np.ndarray:
    pole = (corners[..., 0] ** 2 + corners[..., 2] ** 2) < _ON_AXIS
    u = _unwrap(_around(corners), pole)
    return _poles_take_the_mean(u, pole)


def _face_normals(corners: np.ndarray) -> np.ndarray:
    n = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def plane(corners: np.ndarray, size) -> np.ndarray:
    return np.stack((corners[..., 0] / size[0] + 0.5, 0.5 - corners[..., 2] / size[1]),
                    axis=-1)


def box(corners: np.ndarray, size) -> np.ndarray:
    sx, sy, sz = size
    x, y, z = corners[..., 0] / sx, corners[..., 1] / sy, corners[..., 2] / sz
    axis = np.argmax(np.abs(_face_normals(corners)), axis=1)
    sign = np.sign(_face_normals(corners)[np.arange(len(corners)), axis])
    u = np.empty(x.shape)
    v = np.empty(x.shape)
    faces = {  # (axis, sign) -> (u, v), each face upright seen from outside
        (2, 1): (x + 0.5, y + 0.5), (2, -1): (0.5 - x, y + 0.5),
        (0, 1): (0.5 - z, y + 0.5), (0, -1): (z + 0.5, y + 0.5),
        (1, 1): (x + 0.5, 0.5 - z), (1, -1): (x + 0.5, z + 0.5),
    }
    for (a, s), (fu, fv) in faces.items():
        rows = (axis == a) & (sign == s)
        u[rows], v[rows] = fu[rows], fv[rows]
    return np.stack((u, v), axis=-1)


def sphere(corners: np.ndarray) -> np.ndarray:
    r = np.linalg.norm(corners, axis=-1)
    latitude = np.arcsin(np.clip(np.divide(corners[..., 1], r, out=np.zeros_like(r),
                                           where=r > 0), -1.0, 1.0))
    return np.stack((_longitude(corners), latitude / np.pi + 0.5), axis=-1)


def capsule(corners: np.ndarray, radius: float, height: float) -> np.ndarray:
    s = (height - 2 * radius) / 2  # half the straight part
    y = corners[..., 1]
    d = np.hypot(corners[..., 0], corners[..., 2])
    quarter = radius * np.pi / 2
    arc = np.where(y < -s, radius * np.arctan2(d, -(y + s)),
                   np.where(y <= s, quarter + (y + s),
                            quarter + 2 * s + radius * np.arctan2(y - s, d)))
    return np.stack((_longitude(corners), arc / (2 * quarter + 2 * s)), axis=-1)


def _with_caps(corners: np.ndarray, radius: float, height: float) -> np.ndarray:
    """Cylinder and cone: sides around and along +Y, flat faces planar."""
    uv = np.stack((_longitude(corners), corners[..., 1] / height + 0.5), axis=-1)
    ny = _face_normals(corners)[:, 1]
    top, bottom = ny > 1 - 1e-9, ny < -1 + 1e-9
    x, z = corners[..., 0] / (2 * radius), corners[..., 2] / (2 * radius)
    uv[top] = np.stack((x[top] + 0.5, 0.5 - z[top]), axis=-1)
    uv[bottom] = np.stack((x[bottom] + 0.5, z[bottom] + 0.5), axis=-1)
    return uv


def torus(corners: np.ndarray, major_radius: float) -> np.ndarray:
    d = np.hypot(corners[..., 0], corners[..., 2])
    v = _unwrap(_turns(np.arctan2(corners[..., 1], d - major_radius)))
    return np.stack((_longitude(corners), v), axis=-1)


def primitive_uvs(name: str, params: dict, vertices: np.ndarray, faces: np.ndarray
                  ) -> np.ndarray:
    """(M, 3, 2) float64: the UV of every face corner of primitive `name`."""
    corners = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    if name == "plane":
        uv = plane(corners, params["size"])
    elif name == "box":
        uv = box(corners, params["size"])
    elif name in ("uv_sphere", "icosphere"):
        uv = sphere(corners)
    elif name == "capsule":
        uv = capsule(corners, params["radius"], params["height"])
    elif name in ("cylinder", "cone"):
        uv = _with_caps(corners, params["radius"], params["height"])
    elif name == "torus":
        uv = torus(corners, params["major_radius"])
    else:  # pragma: no cover - every primitive is above
        raise KeyError(name)
    return np.ascontiguousarray(_snap(uv))
