"""The keys that bring in images and sound, and how frames are blurred and composited:
a material's `texture`, `output.background: transparent`, `output.audio` and
`render.motion_blur`.

Files follow the mesh files' rules (storyboard/paths.py): relative to the storyboard's
folder and inside it, a regular file. A texture is decoded here (PNG or JPEG, by its
bytes); a sound file is only checked to be there: whether ffmpeg can decode it is
asked when the output is checked (api.check_output, at `validate` and `render`), since
decoding is the output layer's.
"""
from __future__ import annotations

import os

from animator import properties
from animator.errors import StoryboardError
from animator.storyboard import paths, textures, units
from animator.storyboard.context import Context
from animator.storyboard.model import Audio, MotionBlur, TextureSpec
from animator.storyboard.names import suggestion
from animator.storyboard.times import signed_time
from animator.storyboard.reader import check_keys, mapping
from animator.storyboard.units import fail, is_null
from animator.storyboard.values import read_value
from animator.storyboard.yaml_source import Map, Node, Scalar, kind_name

#: The largest number of renders per frame motion blur may ask for.
MAX_BLUR_SAMPLES = 64
#: The largest shutter, in frame intervals.
MAX_SHUTTER = 2
AUDIO_KEYS = ("file", "offset", "volume")
BLUR_KEYS = ("samples", "shutter")


def _value(node: Map, key: str, what: str) -> Node:
    value = node.get(key)
    if is_null(value):
        raise fail(value if value is not None else node.key_loc(key),
                   f"{what} has no value; write one or leave the key out")
    return value  # type: ignore[return-value]


# ---------------------------------------------------------------- texture

def read_texture(node: Node | None, what: str, ctx: Context) -> TextureSpec | None:
    """A material's `texture:`: a file, or {file, repeat, offset, filter, wrap}."""
    if written_null(node):
        return None
    forms = ("a file like textures/oak.png, or {file: textures/oak.png, repeat: [4, 4], "
             "offset: [0, 0], filter: trilinear, wrap: repeat}")
    if isinstance(node, Scalar):
        return TextureSpec(image=_texture_file(node, f"{what} texture", ctx))
    if not isinstance(node, Map):
        raise fail(node, f"{what} texture must be {forms}; got {kind_name(node)}")
    check_keys(node, f"{what} texture", properties.TEXTURE_KEYS)
    if "file" not in node:
        raise fail(node, f"{what} texture needs a file: {{file: textures/oak.png}}")
    fields: dict = {"image": _texture_file(_value(node, "file", f"{what} texture file"),
                                           f"{what} texture file", ctx)}
    for key in ("offset", "repeat"):
        if key in node:
            prop = properties.get("material", f"texture.{key}")
            fields[key] = read_value(prop, _value(node, key, f"{what} texture {key}"),
                                     f"{what} texture {key}")
    for key, choices in (("filter", properties.TEXTURE_FILTERS),
                         ("wrap", properties.TEXTURE_WRAPS)):
        if key in node:
            fields[key] = units.choice(_value(node, key, f"{what} texture {key}"),
                                       f"{what} texture {key}", choices)
    return TextureSpec(**fields)


def written_null(node: Node | None) -> bool:
    return node is not None and units.written_null(node)


def _texture_file(node: Node, what: str, ctx: Context):
    text = units.string(node, what)
    try:
        return textures.load(text, ctx.folder)
    except textures.TextureFileError as error:
        raise fail(node, str(error)) from None


# ---------------------------------------------------------------- background

def is_transparent(node: Node | None) -> bool:
    """`output.background: transparent` (any case)."""
    return (isinstance(node, Scalar) and node.kind == "str"
            and node.text.strip().lower() == properties.TRANSPARENT)


def read_background(node: Node | None):
    """A color (sRGB), or "transparent"."""
    if is_transparent(node):
        return properties.TRANSPARENT
    if isinstance(node, Scalar) and node.kind == "str":
        hint = suggestion(node.text.strip().lower(), [properties.TRANSPARENT])
        if hint:
            raise fail(node, f"output.background '{node.text}' is not a color{hint}")
    try:
        return units.color(node, "output.background")
    except StoryboardError as error:
        raise StoryboardError(f"{error.message}; or transparent, for straight alpha",
                              error.location) from None


# ---------------------------------------------------------------- audio

def read_audio(node: Node | None, ctx: Context) -> Audio | None:
    """`output.audio`: a sound file, or {file, offset, volume}."""
    if is_null(node):
        return None
    if isinstance(node, Scalar):
        file_node, fields = node, {}
    elif isinstance(node, Map):
        check_keys(node, "output.audio", AUDIO_KEYS)
        if "file" not in node:
            raise fail(node, "output.audio needs a file: {file: sound/track.wav}")
        file_node = _value(node, "file", "output.audio file")
        fields = {}
        if "offset" in node:
            fields["offset"] = signed_time(_value(node, "offset", "output.audio offset"),
                                           "output.audio offset", ctx.fps,
                                           " (the audio's time at frame 0)")
        if "volume" in node:
            v = _value(node, "volume", "output.audio volume")
            fields["volume"] = units.number(v, "output.audio volume (a linear gain)", low=0)
            if fields["volume"] > 16:
                ctx.warn(v.loc, f"output.audio volume is {v.text}: a gain that large "
                                "clips almost everything (1 keeps the sound as it is)")
    else:
        raise fail(node, "output.audio must be a sound file, or {file: sound/track.wav, "
                         f"offset: 0s, volume: 1}}; got {kind_name(node)}")
    text = units.string(file_node, "output.audio file")
    try:
        paths.regular_inside(text, ctx.folder, ctx.folder, "audio file", read=False)
    except paths.FileProblem as problem:
        raise fail(file_node, str(problem)) from None
    path = os.fspath((ctx.folder / text).resolve())
    return Audio(file=text, path=path, **fields)


# ---------------------------------------------------------------- motion blur

def read_motion_blur(node: Node | None, ctx: Context) -> MotionBlur:
    """`render.motion_blur: {samples, shutter}`."""
    if is_null(node):
        return MotionBlur()
    what = "render.motion_blur"
    blur = mapping(node, what, example="{samples: 8, shutter: 0.5}")
    check_keys(blur, what, BLUR_KEYS)
    fields: dict = {}
    if "samples" in blur:
        v = _value(blur, "samples", f"{what} samples")
        samples = units.integer(v, f"{what} samples (renders per frame)")
        if not 1 <= samples <= MAX_BLUR_SAMPLES:
            raise fail(v, f"{what} samples (renders per frame) must be from 1 (no blur) to "
                          f"at most {MAX_BLUR_SAMPLES}, got {v.text}; each sample is a "
                          "whole render of the frame, and 8 to 16 look smooth")
        fields["samples"] = samples
    if "shutter" in blur:
        v = _value(blur, "shutter", f"{what} shutter")
        units.number(v, f"{what} shutter (in frame intervals)", low=0, high=MAX_SHUTTER)
        fields["shutter"] = units.exact(v, f"{what} shutter")
        if fields["shutter"] > 1:
            ctx.warn(v.loc, f"{what} shutter is {v.text}: longer than a frame interval, so "
                            "each frame's blur overlaps the next one's")
    result = MotionBlur(**fields)
    if result.samples == 1 and "shutter" in blur:
        ctx.warn(blur.key_loc("shutter"), f"{what} has samples 1, so there is no blur and "
                                          "the shutter does nothing; samples: 8 is a start")
    return result

