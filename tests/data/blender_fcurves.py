"""Reference samples of Blender F-curves with Bezier keys, for tests/test_bezier.py.

Run with Blender (it writes blender_fcurves.json beside this file):

    blender -b --factory-startup --python tests/data/blender_fcurves.py

Each case is one F-curve: keys at unequally spaced frames, every key's handle types,
the F-curve's Auto Handle Smoothing, free handles where given, and optionally a
Cycles modifier. Blender computes the handles (FCurve.update) and evaluates the curve
(FCurve.evaluate) at many frames; the JSON keeps both, with Blender's version.
"""
import json
import os
import sys

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "blender_fcurves.json")

# unequally spaced keys: a rise, a local maximum, a dip, a steep climb, a plateau
KEYS = [(1.0, 0.0), (7.0, 3.0), (11.0, 2.5), (26.0, -1.0), (30.0, 4.0), (47.0, 4.2)]
# a monotone run, where auto-clamped handles would overshoot a neighbour's value
MONOTONE = [(0.0, 0.0), (2.0, 0.2), (12.0, 5.0), (15.0, 5.1), (27.0, 9.0)]
TYPES = {"auto-clamped": "AUTO_CLAMPED", "auto": "AUTO", "vector": "VECTOR", "free": "FREE"}
SMOOTHING = {"continuous": "CONT_ACCEL", "none": "NONE"}


def case(name, keys, types, smoothing, free=None, cyclic=False):
    """types: one handle type for every key, or (left, right) per key; free: key index
    -> {"left": (dx, dy), "right": (dx, dy)} offsets of free handles."""
    return {"name": name, "keys": keys, "types": types, "smoothing": smoothing,
            "free": free or {}, "cyclic": cyclic}


CASES = []
for kind in ("auto-clamped", "auto", "vector"):
    for smoothing in ("continuous", "none"):
        CASES.append(case(f"{kind}-{smoothing}", KEYS, kind, smoothing))
        CASES.append(case(f"{kind}-{smoothing}-monotone", MONOTONE, kind, smoothing))
for smoothing in ("continuous", "none"):
    # per-key types: runs of automatic keys broken by a vector key and a free one
    mixed = [("auto-clamped", "auto-clamped"), ("auto", "auto"), ("vector", "vector"),
             ("auto-clamped", "auto-clamped"), ("free", "auto-clamped"), ("auto", "auto")]
    CASES.append(case(f"mixed-{smoothing}", KEYS, mixed, smoothing,
                      free={4: {"left": (-2.0, -1.5)}}))
    # free handles inside their interval, both sides of a key, next to automatic ones
    inside = [("auto-clamped", "auto-clamped"), ("free", "free"), ("auto-clamped", "free"),
              ("free", "auto-clamped"), ("auto-clamped", "auto-clamped"),
              ("auto-clamped", "auto-clamped")]
    CASES.append(case(f"free-inside-{smoothing}", KEYS, inside, smoothing,
                      free={1: {"left": (-2.0, -2.0), "right": (1.5, 1.0)},
                            2: {"right": (5.0, -3.0)}, 3: {"left": (-4.0, 0.5)}}))
    # free handles reaching past the other key of their interval (shortened), and
    # two handles that each fit but overlap each other (left as they are). Where both
    # handles of a segment reach past it (the first segment), the time cubic has a
    # flat inflection half way, where Blender's float32 arithmetic moves the value by
    # up to about 1e-5: the samples happen not to fall right there
    over = [("auto-clamped", "free"), ("free", "free"), ("free", "auto-clamped"),
            ("auto-clamped", "free"), ("free", "auto-clamped"), ("auto", "auto")]
    CASES.append(case(f"free-overlapping-{smoothing}", KEYS, over, smoothing,
                      free={0: {"right": (9.0, 6.0)}, 1: {"left": (-8.0, 1.0),
                                                            "right": (3.0, 2.0)},
                            2: {"left": (-3.5, 1.5)}, 3: {"right": (3.0, -2.0)},
                            4: {"left": (-9.0, 3.0)}}))
    for kind in ("auto-clamped", "auto"):
        CASES.append(case(f"cyclic-{kind}-{smoothing}", KEYS[:-1] + [(47.0, 0.0)], kind,
                          smoothing, cyclic=True))


def frames(keys, cyclic):
    first, last = keys[0][0], keys[-1][0]
    lo, hi = (first, last) if cyclic else (first - 2.0, last + 2.0)
    count = 199
    return [lo + (hi - lo) * (i + 0.5) / count for i in range(count)]


def run(c):
    action = bpy.data.actions.new(c["name"])
    fc = action.fcurves.new("location", index=0)
    keys = c["keys"]
    fc.keyframe_points.add(len(keys))
    types = c["types"]
    for i, (kp, (x, y)) in enumerate(zip(fc.keyframe_points, keys)):
        left, right = (types, types) if isinstance(types, str) else types[i]
        kp.co = (x, y)
        kp.interpolation = "BEZIER"
        kp.handle_left_type = TYPES[left]
        kp.handle_right_type = TYPES[right]
        kp.handle_left = (x - 1.0, y)
        kp.handle_right = (x + 1.0, y)
        free = c["free"].get(i, {})
        if "left" in free:
            kp.handle_left = (x + free["left"][0], y + free["left"][1])
        if "right" in free:
            kp.handle_right = (x + free["right"][0], y + free["right"][1])
    fc.extrapolation = "CONSTANT"
    fc.auto_smoothing = SMOOTHING[c["smoothing"]]
    if c["cyclic"]:
        fc.modifiers.new("CYCLES")
    fc.update()
    at = frames(keys, c["cyclic"])
    return {
        **c,
        "free": {str(k): v for k, v in c["free"].items()},
        "handles": [[list(kp.handle_left), list(kp.handle_right)]
                    for kp in fc.keyframe_points],
        "frames": at,
        "values": [fc.evaluate(f) for f in at],
    }


def main():
    data = {"blender": bpy.app.version_string, "cases": [run(c) for c in CASES]}
    with open(OUT, "w") as f:
        json.dump(data, f, separators=(",", ":"))
        f.write("\n")
    print(f"wrote {OUT}: {len(CASES)} cases, Blender {bpy.app.version_string}")


main()
sys.exit(0)
