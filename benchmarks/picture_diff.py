"""Compare the working tree's pictures with another revision's, scene by scene.

    python benchmarks/picture_diff.py [--rev HEAD] [--keep DIR]

A renderer change for speed must not change the pictures: the raster rules stay the
same, so every pixel should be equal or within one 8-bit level (float rounding in a
reordered sum), edges included. This script builds a fixed set of frame states (the
benchmark scenes; every shading model at antialias 1, 2 and 3 with and without back
face culling; orthographic, mirrored, linear + printer tone, the camera inside a box, a
quad through the near plane; five times of every storyboard in storyboards/), renders
each with the working tree and with `--rev` (checked out by `git worktree` into a
temporary folder, run in its own process), and prints, per scene, the largest
difference in levels and how many pixels differ by more than one. Exit code 1 when
any scene differs by more than one level.
"""
from __future__ import annotations

import argparse
import dataclasses
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _render_all(states_file: str, out_file: str) -> None:
    """In the child process: render every pickled state with the animator on sys.path
    (a state that animator cannot draw, one using what it does not have yet, is left
    out)."""
    from animator.render import render

    with open(states_file, "rb") as f:
        states = pickle.load(f)
    images = {}
    for name, state in states.items():
        try:
            images[name] = render(state)
        except ValueError as error:  # e.g. a light type it does not know
            print(f"{name}: not drawn: {error}", file=sys.stderr)
    np.savez_compressed(out_file, **images)


def _variants() -> dict:
    """Small scenes that reach every path of the renderer."""
    import trimesh

    from animator.scene.state import LightState, MaterialState, ObjectState

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from frame_scenes import _camera, _frame, build_scenes

    states = {f"bench-{k}": v for k, v in build_scenes().items()}

    def obj(name, mesh, world, material):
        mesh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        return ObjectState(name=name, world=world, vertices=np.asarray(mesh.vertices, float),
                           faces=np.asarray(mesh.faces, np.int32),
                           vertex_normals=np.asarray(mesh.vertex_normals, float),
                           edges=np.asarray(mesh.edges_unique, np.int32), material=material)

    def turn(deg, axis, at=(0.0, 0.0, 0.0), scale=1.0):
        m = trimesh.transformations.rotation_matrix(np.radians(deg), axis)
        m[:3, :3] *= scale
        m[:3, 3] = at
        return m

    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.8)
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    point = LightState(type="point", direction=np.array([0.0, 0.0, -1.0]),
                       position=np.array([-2.0, 2.0, 3.0]), color=np.array([1.0, 0.6, 0.3]),
                       intensity=2.0, range=8.0)
    for shading in ("wireframe", "hidden-line", "flat", "gouraud", "phong", "blinn-phong"):
        red = MaterialState(color=np.array([0.9, 0.2, 0.1]), diffuse=0.8, specular=0.5,
                            shininess=12.0, shading=shading)
        blue = dataclasses.replace(red, color=np.array([0.1, 0.3, 0.9]), shininess=5.5)
        objects = (obj("ball", sphere, turn(20, [0, 1, 0], (-0.5, 0.1, 0.0)), red),
                   obj("box", box, turn(35, [1, 1, 0], (0.7, -0.1, 0.4)), blue))
        base = _frame((320, 240), _camera(4.0), objects)
        base = dataclasses.replace(base, lights=base.lights + (point,))
        for aa in (1, 2, 3):
            for cull in ("back", "none"):
                states[f"{shading}-aa{aa}-{cull}"] = dataclasses.replace(
                    base, antialias=aa, cull=cull)
        cam = base.camera
        states[f"{shading}-ortho"] = dataclasses.replace(
            base, camera=dataclasses.replace(cam, projection="orthographic", height=3.0))
        mirrored = tuple(dataclasses.replace(o, world=o.world @ np.diag([-1.0, 1, 1, 1]))
                         for o in objects)
        states[f"{shading}-mirror"] = dataclasses.replace(base, objects=mirrored)
        states[f"{shading}-linear-printer"] = dataclasses.replace(
            base, encoding="linear", tone="printer", background=np.array([0.2, 0.2, 0.2]))
        inside = dataclasses.replace(base, camera=dataclasses.replace(
            cam, position=np.array([0.7, -0.1, 0.5]), target=np.array([0.7, -0.1, -3.0])))
        states[f"{shading}-inside-box"] = inside
    quad = trimesh.Trimesh([[-50, -1, 50], [50, -1, 50], [50, -1, -50], [-50, -1, -50]],
                           [[0, 1, 2], [0, 2, 3]], process=False)
    green = MaterialState(color=np.array([0.5, 0.8, 0.5]), diffuse=0.8, specular=0.3,
                          shininess=20.0, shading="phong")
    states["huge-quad-through-near"] = _frame(
        (320, 240), _camera(2.0), (obj("ground", quad, np.eye(4), green),))
    return states


def _storyboard_states() -> dict:
    from animator.api import load, timeline as compile_timeline

    states = {}
    for path in sorted((ROOT / "storyboards").glob("*.yaml")):
        timeline = compile_timeline(load(path))
        duration = float(timeline.duration)
        for i in range(5):
            t = round(duration * i / 4, 6)
            states[f"{path.stem}@{t:g}s"] = timeline.at(t)
    return states


def _rendered_by(root: Path, states_file: Path, out_file: Path) -> dict:
    code = ("import sys; sys.path.insert(0, sys.argv[1]); "
            "sys.path.insert(1, sys.argv[2]); "
            "import picture_diff; picture_diff._render_all(sys.argv[3], sys.argv[4])")
    subprocess.run([sys.executable, "-c", code, str(root), str(ROOT / "benchmarks"),
                    str(states_file), str(out_file)], check=True)
    with np.load(out_file) as data:
        return {k: data[k] for k in data.files}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rev", default="HEAD", help="the revision to compare with")
    parser.add_argument("--keep", help="also save both sets of images (.npz) here")
    args = parser.parse_args(argv)

    sys.path.insert(0, str(ROOT))
    states = {**_variants(), **_storyboard_states()}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        tree = tmp / "tree"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q",
                        str(tree), args.rev], check=True)
        try:
            states_file = tmp / "states.pkl"
            states_file.write_bytes(pickle.dumps(states))
            ours = _rendered_by(ROOT, states_file, tmp / "ours.npz")
            theirs = _rendered_by(tree, states_file, tmp / "theirs.npz")
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(tree)], check=False)
        if args.keep:
            keep = Path(args.keep)
            keep.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(keep / "working-tree.npz", **ours)
            np.savez_compressed(keep / f"{args.rev}.npz", **theirs)
    worst = 0
    print(f"{'scene':34s} {'max':>4s} {'>1 level':>9s} {'=1 level':>9s}   (against {args.rev})")
    for name in states:
        if name not in theirs:
            print(f"{name:34s} new: {args.rev} cannot draw it")
            continue
        a, b = ours[name].astype(np.int16), theirs[name].astype(np.int16)
        if a.shape != b.shape:
            print(f"{name:34s} shape {a.shape} vs {b.shape}")
            worst = 255
            continue
        d = np.abs(a - b).max(axis=2)
        worst = max(worst, int(d.max()))
        print(f"{name:34s} {int(d.max()):4d} {int((d > 1).sum()):9d} {int((d == 1).sum()):9d}")
    print(f"largest difference over {len(states)} scenes: {worst} level(s)")
    return 1 if worst > 1 else 0


if __name__ == "__main__":
    sys.exit(main())
