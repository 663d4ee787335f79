"""Authoring checks: things a storyboard may legally say but probably does not mean.

They are warnings, never errors, and each names the place to look, as
`FILE:LINE:COL: warning: ...` (the CLI prints them; `animator validate` and
`animator render` run them):

- a key under `orientation` more than 180 degrees from the previous key: slerp takes
  the short way round, the other way from the one written;
- the camera passing through an object: its near plane cuts the object open (or the
  camera is inside a closed one), at the frames named;
- an object that is visible but never enters the camera's view, at any frame.

The camera checks sample the output frames (all of them, or an even spread of
MAX_FRAMES for long storyboards) through `Timeline.at`, the same frame states the
renderer draws.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from animator.errors import Location
from animator.scene.build import cross3
from animator.storyboard.model import Storyboard
from animator.tweening.track import Timeline

#: At most this many frames are sampled for the camera checks.
MAX_FRAMES = 600


@dataclass(frozen=True)
class Finding:
    """One warning: where to look and what is probably wrong."""

    location: Location | None
    message: str

    def __str__(self) -> str:
        return f"{self.location}: warning: {self.message}" if self.location \
            else f"warning: {self.message}"


def check(sb: Storyboard, timeline: Timeline | None = None,
          max_frames: int = MAX_FRAMES) -> list[Finding]:
    """Every authoring warning for the storyboard, in file order."""
    if timeline is None:
        from animator.api import timeline as compile_timeline

        timeline = compile_timeline(sb)
    findings = orientation_turns(sb)
    findings += camera_checks(sb, timeline, max_frames)
    return sorted(findings, key=lambda f: (f.location.line, f.location.col)
                  if f.location else (0, 0))


# ---------------------------------------------------------------- orientation

def _seconds(t: Fraction) -> str:
    return f"{t.numerator} s" if t.denominator == 1 else f"{float(t):.4g} s"


_NUMBER = re.compile(r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?")


def _number_at(sb: Storyboard, loc: Location | None, after_key: str | None = None
               ) -> float | None:
    """The number written at `loc` in the source (after `key:` when given)."""
    if loc is None or not sb.source_text:
        return None
    lines = sb.source_text.splitlines()
    if not 0 < loc.line <= len(lines):
        return None
    text = lines[loc.line - 1][loc.col - 1:]
    if after_key is not None:
        m = re.match(rf"{after_key}\s*:\s*", text)
        if not m:
            return None
        text = text[m.end():]
    m = _NUMBER.match(text)
    return float(m.group()) if m else None


def _written_turn(sb: Storyboard, path: str | None) -> tuple[np.ndarray, float] | None:
    """(unit axis, degrees) of an orientation written as {axis, angle} at `path`."""
    if path is None:
        return None
    for base in (path, f"{path}.value"):
        angle = _number_at(sb, sb.locations.get(f"{base}.angle"), "angle")
        axis = [_number_at(sb, sb.locations.get(f"{base}.axis.{i}")) for i in range(3)]
        if angle is not None and None not in axis:
            a = np.asarray(axis, dtype=float)
            n = math.hypot(*axis)  # [1e308, 1e308, 0]: no square overflows
            if n > 0:
                return a / n, angle
    return None


def _key_path(sb: Storyboard, key) -> str | None:
    for path, loc in sb.locations.items():
        if loc == key.location and path.startswith("keyframes.") and \
                path.endswith("." + key.target.split(".", 1)[1]):
            return path
    return None


def orientation_turns(sb: Storyboard) -> list[Finding]:
    """A key under `orientation` more than 180 degrees from the previous one.

    When both keys are written as {axis, angle} about one axis, the turn as written is
    the difference of the angles (so 0 -> 720 is two turns, which slerp makes none);
    otherwise it is read from the quaternions (more than 180 degrees apart when their
    dot product is negative)."""
    findings = []
    for obj in sb.objects.values():
        target = f"{obj.name}.orientation"
        keys = [k for k in sb.keys() if k.target == target]
        if not keys:
            continue
        previous = None
        if keys[0].time > 0:  # the implicit key at 0: the definition, or no rotation
            path = f"objects.{obj.name}.orientation"
            loc = sb.locations.get(path)
            if loc is not None:  # written in the definition
                since, start = f"its definition (line {loc.line})", _written_turn(sb, path)
            else:  # no rotation: the same as 0 degrees about any axis
                since, start = "its start (no rotation)", (np.array([0.0, 1.0, 0.0]), 0.0)
            previous = (Fraction(0), obj.orientation or (1.0, 0.0, 0.0, 0.0), since, start)
        for key in keys:
            written = _written_turn(sb, _key_path(sb, key))
            if previous is not None and previous[0] != key.time:  # a cut does not tween
                message = _turn_problem(target, previous, key, written)
                if message:
                    findings.append(Finding(key.location, message))
            since = f"the key at {_seconds(key.time)} (line {key.location.line})"
            previous = (key.time, key.value, since, written)
    return findings


def _about(axis: np.ndarray) -> str:
    return f"about [{', '.join(f'{c:.4g}' for c in axis + 0.0)}]"


def _turn_problem(target: str, previous, key, written) -> str | None:
    t0, q0, since, written0 = previous
    dot = float(np.clip(np.dot(np.asarray(q0, float), np.asarray(key.value, float)), -1, 1))
    short = math.degrees(2 * math.acos(min(1.0, abs(dot))))  # what slerp turns
    advice = ("to turn the long way, add keys in between (each less than 180° from the "
              "last), or key rotation, whose Euler angles tween as written")
    if written is not None and written0 is not None:
        (axis0, angle0), (axis1, angle1) = written0, written
        same = float(np.dot(axis0, axis1))
        zero = abs(angle0) < 1e-12 or abs(angle1) < 1e-12  # no rotation has any axis
        if zero or abs(abs(same) - 1) < 1e-9:
            if not zero and same < 0:
                angle1 = -angle1
            axis = axis1 if abs(angle1) >= 1e-12 else axis0
            turn = abs(angle1 - angle0)
            if abs(turn - 180) <= 1e-9:
                return (f"{target} turns exactly 180° {_about(axis)} from {since} to this key: "
                        "slerp may go either way round; add a key in between to choose the "
                        "way")
            if turn < 180:
                return None
            about = _about(axis)
            rest = turn % 360
            if abs(rest) < 1e-6 or abs(rest - 360) < 1e-6:
                result = "it does not turn at all (both keys are the same orientation)"
            elif abs(rest - 180) < 1e-6:
                result = "exactly 180°, either way round"
            elif rest < 180:
                result = f"it turns {rest:.4g}°, the same way"
            else:
                result = f"it turns {360 - rest:.4g}°, the other way round"
            return (f"{target} turns {turn:.4g}° {about} from {since} to this key as "
                    f"written, but orientation slerps along the shortest arc: {result}; "
                    f"{advice}")
    if dot < -1e-9:
        return (f"{target} is more than 180° round from {since} as written, but "
                f"orientation slerps along the shortest arc: it turns {short:.4g}° the "
                f"other way round; {advice}")
    if abs(dot) <= 1e-9:
        return (f"{target} is exactly 180° from {since}: slerp may go either way round; "
                "add a key in between to choose the way")
    return None


# ---------------------------------------------------------------- the camera

def sampled_frames(timeline: Timeline, max_frames: int = MAX_FRAMES) -> list[int]:
    count = timeline.frame_count
    if count <= max_frames:
        return list(range(count))
    return sorted({round(i * (count - 1) / (max_frames - 1)) for i in range(max_frames)})


def view_basis(position: np.ndarray, target: np.ndarray, up: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(right, up, forward) of a camera, with the contract's fallbacks: looking down -Z
    when at its target; up [0, 0, -1] when up is parallel to the view, then [0, 1, 0]."""
    forward = np.asarray(target, float) - np.asarray(position, float)
    norm = np.linalg.norm(forward)
    forward = forward / norm if norm > 1e-12 else np.array([0.0, 0.0, -1.0])
    for candidate in (np.asarray(up, float), np.array([0.0, 0.0, -1.0]),
                      np.array([0.0, 1.0, 0.0])):
        right = cross3(forward, candidate)
        if np.linalg.norm(right) > 1e-9 * max(np.linalg.norm(candidate), 1e-300):
            break
    right = right / np.linalg.norm(right)
    return right, cross3(right, forward), forward


@dataclass(frozen=True)
class _View:
    position: np.ndarray
    right: np.ndarray
    up: np.ndarray
    forward: np.ndarray
    near: float
    far: float
    perspective: bool
    tx: float  # perspective: tan of the half field of view across; ortho: half width
    ty: float

    @staticmethod
    def of(state) -> "_View":
        cam = state.camera
        right, up, forward = view_basis(cam.position, cam.target, cam.up)
        width, height = state.size
        aspect = width / height
        if cam.projection == "orthographic":
            ty = cam.height / 2
            return _View(np.asarray(cam.position, float), right, up, forward, cam.near,
                         cam.far, False, ty * aspect, ty)
        ty = math.tan(math.radians(cam.fov) / 2)
        return _View(np.asarray(cam.position, float), right, up, forward, cam.near, cam.far,
                     True, ty * aspect, ty)

    def coords(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) world points -> (n, 3) view coordinates (x right, y up, d ahead)."""
        rel = points - self.position
        return np.stack([rel @ self.right, rel @ self.up, rel @ self.forward], axis=1)

    def near_half(self) -> tuple[float, float]:
        if self.perspective:
            return self.near * self.tx, self.near * self.ty
        return self.tx, self.ty


def _world(obj) -> np.ndarray:
    m = np.asarray(obj.world, float)
    return np.asarray(obj.vertices, float) @ m[:3, :3].T + m[:3, 3]


def in_view(view: _View, v: np.ndarray) -> bool:
    """False only if the points are surely outside the view: all of them beyond one
    plane of the view's frustum (the classic culling test; it may say True for an
    object that is just outside a corner)."""
    x, y, d = v[:, 0], v[:, 1], v[:, 2]
    if np.all(d < view.near) or np.all(d > view.far):
        return False
    if view.perspective:
        tests = (x > d * view.tx, x < -d * view.tx, y > d * view.ty, y < -d * view.ty)
    else:
        tests = (x > view.tx, x < -view.tx, y > view.ty, y < -view.ty)
    return not any(np.all(t) for t in tests)


def near_plane_cut(view: _View, v: np.ndarray, faces: np.ndarray, closed: bool) -> str | None:
    """'cut' if the object's surface crosses the visible part of the near plane,
    'inside' if the near plane's centre is inside the (closed) object, else None."""
    s = v[:, 2] - view.near
    if not (s.min() < 0 <= s.max()):  # every vertex on one side: no face crosses
        return None
    sf = s[faces]  # (m, 3)
    crossing = (sf.min(axis=1) < 0) & (sf.max(axis=1) >= 0)
    if not np.any(crossing):
        return None
    f = faces[crossing]
    sv = s[f]
    pts = v[f][:, :, :2]  # (k, 3 corners, xy)
    ends = []
    for a, b in ((0, 1), (1, 2), (2, 0)):
        sa, sb = sv[:, a], sv[:, b]
        cross = (sa < 0) != (sb < 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(cross, sa / (sa - sb), np.nan)
        p = pts[:, a] + (pts[:, b] - pts[:, a]) * u[:, None]
        ends.append(np.where(cross[:, None], p, np.nan))
    ends = np.stack(ends, axis=1)  # (k, 3 edges, xy); two of the three are crossings
    order = np.argsort(np.isnan(ends[:, :, 0]), axis=1, kind="stable")
    p0 = np.take_along_axis(ends, order[:, :1, None], axis=1)[:, 0]
    p1 = np.take_along_axis(ends, order[:, 1:2, None], axis=1)[:, 0]
    ok = ~(np.isnan(p0).any(axis=1) | np.isnan(p1).any(axis=1))
    p0, p1 = p0[ok], p1[ok]
    if len(p0) == 0:
        return None
    hx, hy = view.near_half()
    if np.any(_segments_hit_box(p0, p1, hx, hy)):
        return "cut"
    if closed:
        # the near plane's centre inside the slice of a closed surface: odd crossings
        # of the ray from the centre along +x
        y0, y1 = p0[:, 1], p1[:, 1]
        straddle = (y0 > 0) != (y1 > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = p0[:, 0] + (p1[:, 0] - p0[:, 0]) * (0 - y0) / (y1 - y0)
        if np.count_nonzero(straddle & (xc > 0)) % 2 == 1:
            return "inside"
    return None


def _segments_hit_box(p0: np.ndarray, p1: np.ndarray, hx: float, hy: float) -> np.ndarray:
    """Liang-Barsky: does each segment p0-p1 meet the box |x| <= hx, |y| <= hy?"""
    d = p1 - p0
    t0 = np.zeros(len(p0))
    t1 = np.ones(len(p0))
    hit = np.ones(len(p0), dtype=bool)
    for axis, h in ((0, hx), (1, hy)):
        for sign in (-1.0, 1.0):
            # inside when sign * (p0 + t d) <= h
            q = h - sign * p0[:, axis]
            pdir = sign * d[:, axis]
            parallel = np.abs(pdir) < 1e-300
            hit &= ~(parallel & (q < 0))
            with np.errstate(divide="ignore", invalid="ignore"):
                r = q / pdir
            entering = ~parallel & (pdir < 0)
            leaving = ~parallel & (pdir > 0)
            t0 = np.where(entering, np.maximum(t0, r), t0)
            t1 = np.where(leaving, np.minimum(t1, r), t1)
    return hit & (t0 <= t1)


def _closed(sb: Storyboard, name: str) -> bool:
    obj = sb.objects.get(name)
    if obj is None:
        return False
    return watertight(np.asarray(obj.mesh.faces))


def watertight(faces: np.ndarray) -> bool:
    """trimesh's `Trimesh.is_watertight` for these faces (no vertices merged): every
    edge, its two ends in either order, belongs to exactly two faces. Here in numpy:
    importing trimesh and the parts of scipy it loads took most of a second of every
    render's start-up, for this one test."""
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    if len(f) == 0:
        return True  # (as trimesh: no edge is open)
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    keys = e[:, 0] * (np.int64(e.max()) + 1) + e[:, 1]
    _, counts = np.unique(keys, return_counts=True)
    return bool((counts == 2).all())


def _ranges(frames: list[int], sampled: list[int]) -> list[tuple[int, int]]:
    """Runs of consecutive sampled frames."""
    position = {f: i for i, f in enumerate(sampled)}
    runs: list[tuple[int, int]] = []
    for f in frames:
        if runs and position[f] == position[runs[-1][1]] + 1:
            runs[-1] = (runs[-1][0], f)
        else:
            runs.append((f, f))
    return runs


def _when(timeline: Timeline, runs: list[tuple[int, int]]) -> str:
    parts = []
    for a, b in runs[:3]:
        ta, tb = timeline.frame_time(a), timeline.frame_time(b)
        parts.append(f"{_seconds(ta)} (frame {a})" if a == b else
                     f"{_seconds(ta)} to {_seconds(tb)} (frames {a}-{b})")
    more = f" and {len(runs) - 3} more times" if len(runs) > 3 else ""
    return ", ".join(parts) + more


def _camera_location(sb: Storyboard, t: Fraction, obj: str,
                     camera: str = "camera") -> Location | None:
    """Where to look for the live camera's move there: its key the move arrives at,
    else the object's, else the definitions (the camera's, then the object's)."""
    for targets in ((f"{camera}.position", f"{camera}.look_at"), (f"{obj}.position",)):
        keys = [k for k in sb.keys() if k.target in targets]
        if keys:
            after = [k for k in keys if k.time >= t]
            return (after[0] if after else keys[-1]).location
    defined = sb.where("camera") if camera == "camera" else sb.where(f"cameras.{camera}")
    return defined or sb.where(f"objects.{obj}")


def _the_camera(camera: str) -> str:
    """How a message names a camera: 'the camera', or 'camera NAME' of several."""
    return "the camera" if camera == "camera" else f"camera '{camera}'"


def _clear_of_near_plane(view: _View, obj, bounds: dict) -> bool:
    """True if the object's bounding sphere lies wholly before or behind the near
    plane, so no face of it can cross the plane (cheap: no vertex is transformed)."""
    key = id(obj.vertices)
    if key not in bounds:
        v = np.asarray(obj.vertices, float)
        centre = (v.min(axis=0) + v.max(axis=0)) / 2
        bounds[key] = (obj.vertices, centre, float(np.sqrt(((v - centre) ** 2).sum(1).max())))
    _, centre, radius = bounds[key]
    m = np.asarray(obj.world, float)
    scale = float(np.sqrt((m[:3, :3] ** 2).sum(axis=0).max()))
    d = float((m[:3, :3] @ centre + m[:3, 3] - view.position) @ view.forward)
    reach = radius * scale * (1 + 1e-9) + 1e-12
    return d - reach > view.near or d + reach < view.near


def camera_checks(sb: Storyboard, timeline: Timeline, max_frames: int = MAX_FRAMES
                  ) -> list[Finding]:
    """The near-plane and never-in-view checks over the sampled frames."""
    sampled = sampled_frames(timeline, max_frames)
    cut: dict[str, list[int]] = {}
    inside: dict[str, list[int]] = {}
    seen: dict[str, bool] = {}  # name -> entered the view at some frame
    closed: dict[str, bool] = {}
    bounds: dict[int, tuple[np.ndarray, np.ndarray, float]] = {}
    for i in sampled:
        state = timeline.at(timeline.frame_time(i))
        live = timeline.live_camera(timeline.frame_time(i))
        view = _View.of(state)
        for obj in state.objects:
            if len(obj.vertices) == 0 or len(obj.faces) == 0:
                continue
            if seen.get(obj.name) and _clear_of_near_plane(view, obj, bounds):
                continue  # nothing to learn from its vertices in this frame
            v = view.coords(_world(obj))
            if not np.all(np.isfinite(v)):
                continue
            name = obj.name
            if not seen.get(name):
                seen[name] = in_view(view, v)
            if name not in closed:
                closed[name] = _closed(sb, name)
            what = near_plane_cut(view, v, np.asarray(obj.faces), closed[name])
            if what == "cut":
                cut.setdefault((live, name), []).append(i)
            elif what == "inside":
                inside.setdefault((live, name), []).append(i)
    findings = []
    for (camera, name), frames in cut.items():
        runs = _ranges(frames, sampled)
        at = _camera_location(sb, timeline.frame_time(frames[0]), name, camera)
        findings.append(Finding(at, (
            f"{_the_camera(camera)} passes through the near plane of '{name}' at "
            f"{_when(timeline, runs)}: the object is drawn cut open there. Move the "
            f"camera (or the object) apart, or lower {camera}.near")))
    for (camera, name), frames in inside.items():
        runs = _ranges(frames, sampled)
        at = _camera_location(sb, timeline.frame_time(frames[0]), name, camera)
        findings.append(Finding(at, (
            f"{_the_camera(camera)} is inside '{name}' at {_when(timeline, runs)}: its faces "
            "are seen from behind there (culled, or lit from inside with cull: none)")))
    checked = "every frame" if len(sampled) == timeline.frame_count else \
        f"{len(sampled)} frames spread over the video"
    for name, entered in seen.items():
        if not entered:
            findings.append(Finding(sb.where(f"objects.{name}"), (
                f"object '{name}' never enters the camera's view (checked {checked}); is "
                "it where you meant, or is the camera looking the other way?")))
    return findings
