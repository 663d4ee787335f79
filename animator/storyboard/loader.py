"""load(path): a storyboard file in, a validated, immutable Storyboard out.

The steps, each in its own module:
  yaml_source  safe YAML -> located values (every key's line and column)
  names        entity names, "did you mean" suggestions
  units        numbers, times, colors, vectors, orientations
  sections     output, render, camera, lights, materials
  meshes       primitives and `mesh:` specs (mesh_files: files; paths: safety)
  objects      objects, parents, morphs, aims, tracks
  groups       groups of objects, lights or materials
  times        key-frame times: absolute, relative, named
  keyframes    key frames and their keys (stagger: GSAP's offsets for groups)
Every problem is one StoryboardError at FILE:LINE:COL; legal but suspicious things are
StoryboardWarnings.
"""
from __future__ import annotations

import os
from pathlib import Path

from animator.errors import Location, StoryboardError
from animator.storyboard import sections
from animator.storyboard.context import Context
from animator.storyboard.groups import read_groups
from animator.storyboard.keyframes import Scene, check_look_at, read_keyframes
from animator.storyboard.model import Storyboard
from animator.storyboard.names import article, name_problem
from animator.storyboard.objects import finish_objects, read_objects
from animator.storyboard.reader import check_keys
from animator.storyboard.units import exact, fail, is_null, string
from animator.storyboard.yaml_source import Map, Node, Scalar, kind_name, parse

TOP_KEYS = ("version", "title", "output", "render", "camera", "cameras", "lights",
            "materials", "objects", "groups", "keyframes")
SECTIONS = {"materials": "material", "lights": "light", "objects": "object",
            "cameras": "camera", "groups": "group"}


def load(path: str | os.PathLike) -> Storyboard:
    """Read and check the storyboard at `path`."""
    file = os.fspath(path)
    text = _read_text(file)
    return loads(text, file)


def loads(text: str, file: str = "<storyboard>", folder: str | os.PathLike | None = None
          ) -> Storyboard:
    """Check storyboard `text`; `file` names it in messages, mesh files are looked up
    in `folder` (default: the folder of `file`)."""
    document = parse(text, file)
    root = document.root
    if root is None:
        root = Map(Location(file, 1, 1))
    if not isinstance(root, Map):
        raise fail(root, f"a storyboard is a mapping of sections (version, output, objects, "
                         f"keyframes, ...), got {kind_name(root)}")
    check_keys(root, "the storyboard", TOP_KEYS)
    base = Path(folder) if folder is not None else Path(file).parent
    ctx = Context(file=file, folder=base.resolve())

    _check_version(root.get("version"))
    title = None
    if not is_null(root.get("title")):
        title = string(root.get("title"), "title", allow_numbers=True)
    _check_names(root, ctx)

    output, duration_node = sections.read_output(root.get("output"), ctx)
    render = sections.read_render(root.get("render"), ctx)
    materials = sections.read_materials(root.get("materials"), ctx)
    lights = _free_default_light(sections.read_lights(root.get("lights"), ctx), ctx)
    drafts = read_objects(root.get("objects"), ctx, materials)
    camera = sections.read_camera(root.get("camera"), ctx)
    cameras = sections.read_cameras(root.get("cameras"), ctx)
    for name, cam in [("camera", camera), *cameras.items()]:
        if isinstance(cam.look_at, str):
            node = root.get("camera") if name == "camera" else root.get("cameras").get(name)  # type: ignore[union-attr]
            assert isinstance(node, Map)
            check_look_at(cam.look_at, node.get("look_at"), drafts, ctx)  # type: ignore[arg-type]
    groups = read_groups(root.get("groups"), ctx, {
        "object": list(drafts), "light": list(lights),
        "material": [m for m in materials if "." not in m]})

    duration = None
    if duration_node is not None:
        duration = (sections.read_duration(duration_node, ctx), duration_node)
    keyframes = read_keyframes(root.get("keyframes"), ctx,
                               Scene(drafts, lights, materials, camera, cameras, groups),
                               duration)
    objects = finish_objects(drafts)

    if duration is not None:
        output = _replace(output, duration=duration[0])
    elif keyframes:  # the last key frame, or the last key a stagger put after it
        output = _replace(output, duration=max([keyframes[-1].time] +
                                               [k.time for kf in keyframes for k in kf.keys]))
    _check_frame_count(output, document.locations, len(keyframes), file)
    _warn_bare_times(root, output.fps, ctx)
    if output.loop and output.duration == 0:
        ctx.warn(root.get("output").loc,  # type: ignore[union-attr]
                 "output.loop is true but the video lasts 0 s: there is nothing to loop")

    return Storyboard(
        path=file, name=Path(file).stem, title=title, output=output, render=render,
        camera=camera, lights=lights, materials=materials, objects=objects,
        keyframes=keyframes, source_text=text, locations=document.locations,
        cameras=cameras, groups={name: g.members for name, g in groups.items()},
        files=tuple(str(base / name) for name in ctx.meshes.files),
    )


def _free_default_light(lights: dict, ctx: Context) -> dict:
    """Rename the implicit light if an object or material already took its name."""
    from dataclasses import replace

    name = "default-light"
    if name not in lights or ctx.kinds.get(name, "light") == "light":
        return lights
    free = next(f"{name}-{i}" for i in range(1, 10**6) if f"{name}-{i}" not in ctx.kinds)
    return {free: replace(lights[name], name=free)}


def _check_frame_count(output, locations: dict, keyframe_count: int, file: str) -> None:
    """Refuse absurd frame counts before anything renders, naming the limit."""
    from animator.frames import MAX_FRAMES, frame_count

    count = frame_count(output.duration, output.fps, output.loop)
    if count <= MAX_FRAMES:
        return
    where = next((locations[k] for k in ("output.duration", f"keyframes.{keyframe_count - 1}.at",
                                         "output.fps") if k in locations), Location(file, 1, 1))
    raise StoryboardError(
        f"{float(output.duration):g} s at {output.fps} fps is {count:,} frames; the limit is "
        f"{MAX_FRAMES:,} frames (about {MAX_FRAMES // 30 // 60} minutes at 30 fps)", where)


def _warn_bare_times(root: Map, fps, ctx: Context) -> None:
    """A time written without a unit is seconds; over BARE_TIME_WARN of them, for the
    first `at` and for output.duration, it was probably meant as milliseconds (or
    frames): say what it means, once."""
    import math

    from animator.properties import BARE_TIME_WARN
    from animator.storyboard.units import bare_seconds, time as read_time
    from animator.storyboard.yaml_source import Seq

    written = []
    out = root.get("output")
    if isinstance(out, Map) and "duration" in out:
        written.append(("output.duration", out.get("duration")))
    frames = root.get("keyframes")
    if isinstance(frames, Seq):
        written.extend(("key frame time (at)", item.get("at")) for item in frames.items
                       if isinstance(item, Map) and "at" in item)
    warned = set()
    for what, node in written:
        if what in warned or node is None or not bare_seconds(node):
            continue
        try:
            seconds = read_time(node, what, fps)
        except StoryboardError:  # read in its own way (and checked) elsewhere
            continue
        if seconds <= BARE_TIME_WARN:
            continue
        warned.add(what)
        text = node.text.strip()
        count = math.floor(seconds * fps) + 1
        ctx.warn(node.loc, f"{what} is {text} with no unit, so {text} seconds "
                           f"({float(seconds) / 60:.3g} minutes, {count:,} frames at {fps} "
                           f"fps); if you meant milliseconds, write '{text}ms' (or "
                           f"'{text}f' for frames); write '{text}s' to keep seconds")


def _replace(output, **changes):
    from dataclasses import replace
    return replace(output, **changes)


def _read_text(file: str) -> str:
    try:
        data = Path(file).read_bytes()
    except FileNotFoundError:
        raise StoryboardError(f"storyboard '{file}' does not exist") from None
    except IsADirectoryError:
        raise StoryboardError(f"storyboard '{file}' is a folder, not a file") from None
    except OSError as error:
        raise StoryboardError(f"storyboard '{file}' cannot be read: "
                              f"{error.strerror or error}") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        before = data[: error.start]
        line = before.count(b"\n") + 1
        col = len(before) - (before.rfind(b"\n") + 1) + 1
        raise StoryboardError("the storyboard is not UTF-8 text (a byte "
                              f"0x{data[error.start]:02x} cannot be decoded); save it as "
                              "UTF-8", Location(file, line, col)) from None


def _check_version(node: Node | None) -> None:
    if node is None:
        return
    if isinstance(node, Scalar) and node.kind == "number" and \
            not isinstance(node.value, float) and exact(node, "version") == 1:
        return
    shown = node.text if isinstance(node, Scalar) else kind_name(node)
    raise fail(node, f"version must be 1 (the only version of the storyboard format), "
                     f"got {shown}")


def _check_names(root: Map, ctx: Context) -> None:
    """Names valid, not reserved, unique across objects, lights and materials."""
    written = []
    for section, kind in SECTIONS.items():
        node = root.get(section)
        if isinstance(node, Map):
            written.extend((entry.key_loc, name, kind) for name, entry in node.entries.items())
    written.sort(key=lambda item: (item[0].line, item[0].col))
    seen: dict[str, tuple[Location, str]] = {}
    for loc, name, kind in written:
        if kind == "camera" and name == "camera":
            raise fail(loc, "the camera named 'camera' is the top-level camera; give the "
                            "cameras under cameras: other names")
        problem = name_problem(name)
        if problem:
            raise fail(loc, f"{kind} name {problem}")
        if name in seen:
            first_loc, first_kind = seen[name]
            both = (f"two {kind}s" if kind == first_kind
                    else f"both {article(first_kind)} (line {first_loc.line}) and {article(kind)}")
            raise fail(loc, f"the name '{name}' is used by {both}; names must be unique "
                            "across objects, lights, materials, cameras and groups")
        seen[name] = (loc, kind)
        ctx.kinds[name] = kind
