"""Make the example storyboards' assets: every image, mesh and sound here is drawn or
computed by this script (Pillow and numpy), so nothing has an unclear licence.

    python storyboards/make_assets.py        # writes them beside the storyboards

- textures/checker.png   a 64 x 64 checkerboard of two tile colors (8 x 8 squares)
- meshes/die.obj         a die: a cube with flat normals (vn) and a UV per face
  corner (vt) into its own texture (mtllib die.mtl, map_Kd die.png)
- meshes/die.png         the die's faces, 1 to 6 pips, in a 3 x 2 atlas
- sound/chime.wav        four bell-like notes at 0.5, 1.5, 2.5 and 3.5 s (4 s, mono
  22.05 kHz), for storyboards/sound.yaml

The output is the same every time (no randomness, no dates).
"""
from __future__ import annotations

import wave
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

HERE = Path(__file__).resolve().parent
CELL = 128  # pixels per die face in the atlas


def checker(path: Path) -> None:
    tiles = (np.indices((8, 8)).sum(axis=0) % 2).repeat(8, axis=0).repeat(8, axis=1)
    light, dark = np.array([222, 214, 196]), np.array([70, 92, 120])
    pixels = np.where(tiles[..., None] == 0, light, dark).astype(np.uint8)
    Image.fromarray(pixels).save(path, optimize=True)


PIPS = {1: [(0.5, 0.5)], 2: [(0.27, 0.27), (0.73, 0.73)],
        3: [(0.27, 0.27), (0.5, 0.5), (0.73, 0.73)],
        4: [(0.27, 0.27), (0.73, 0.27), (0.27, 0.73), (0.73, 0.73)],
        5: [(0.27, 0.27), (0.73, 0.27), (0.5, 0.5), (0.27, 0.73), (0.73, 0.73)],
        6: [(0.27, 0.25), (0.73, 0.25), (0.27, 0.5), (0.73, 0.5), (0.27, 0.75), (0.73, 0.75)]}


def die_texture(path: Path) -> None:
    """Faces 1..6 in a 3 x 2 atlas, left to right, top row first."""
    image = Image.new("RGB", (3 * CELL, 2 * CELL), (236, 232, 222))
    draw = ImageDraw.Draw(image)
    for n in range(1, 7):
        col, row = (n - 1) % 3, (n - 1) // 3
        x0, y0 = col * CELL, row * CELL
        draw.rounded_rectangle((x0 + 3, y0 + 3, x0 + CELL - 4, y0 + CELL - 4), radius=18,
                               outline=(190, 180, 165), width=3)
        color = (196, 30, 40) if n == 1 else (30, 30, 36)
        radius = 15 if n == 1 else 11
        for px, py in PIPS[n]:
            cx, cy = x0 + px * CELL, y0 + py * CELL
            draw.ellipse((cx - radius, cy - radius, cx + radius, cy + radius), fill=color)
    image.save(path, optimize=True)


# each face: outward normal, its corners counter-clockwise seen from outside (from
# the image's bottom-left), and the pips it shows (opposite faces add up to 7)
FACES = [
    ((0, 0, 1), [(-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)], 1),
    ((0, 0, -1), [(1, -1, -1), (-1, -1, -1), (-1, 1, -1), (1, 1, -1)], 6),
    ((1, 0, 0), [(1, -1, 1), (1, -1, -1), (1, 1, -1), (1, 1, 1)], 2),
    ((-1, 0, 0), [(-1, -1, -1), (-1, -1, 1), (-1, 1, 1), (-1, 1, -1)], 5),
    ((0, 1, 0), [(-1, 1, 1), (1, 1, 1), (1, 1, -1), (-1, 1, -1)], 3),
    ((0, -1, 0), [(-1, -1, -1), (1, -1, -1), (1, -1, 1), (-1, -1, 1)], 4),
]


def die_mesh(obj: Path, mtl: Path) -> None:
    corners = sorted({c for _, quad, _ in FACES for c in quad})
    index = {c: i + 1 for i, c in enumerate(corners)}
    lines = ["# a die: 8 shared vertices, a UV per face corner into die.png, flat normals",
             "mtllib die.mtl"]
    lines += [f"v {x * 0.5:g} {y * 0.5:g} {z * 0.5:g}" for x, y, z in corners]
    uvs, faces = [], []
    inset = 2 / (3 * CELL)  # keep the samples off the next cell
    for k, (normal, quad, pips) in enumerate(FACES):
        col, row = (pips - 1) % 3, (pips - 1) // 3
        u0, u1 = col / 3 + inset, (col + 1) / 3 - inset
        v1, v0 = 1 - row / 2 - inset, 1 - (row + 1) / 2 + inset  # row 0 is the top
        base = len(uvs)
        uvs += [(u0, v0), (u1, v0), (u1, v1), (u0, v1)]
        lines_face = [f"{index[c]}/{base + j + 1}/{k + 1}" for j, c in enumerate(quad)]
        faces.append("f " + " ".join(lines_face))
    lines += [f"vt {u:.6f} {v:.6f}" for u, v in uvs]
    lines += [f"vn {x} {y} {z}" for (x, y, z), _, _ in FACES]
    lines += ["usemtl die"] + faces
    obj.write_text("\n".join(lines) + "\n")
    mtl.write_text("newmtl die\nKd 1 1 1\nmap_Kd die.png\n")


def chime(path: Path, rate: int = 22050) -> None:
    t = np.arange(4 * rate) / rate
    signal = np.zeros_like(t)
    for start, frequency in ((0.5, 523.25), (1.5, 659.25), (2.5, 783.99), (3.5, 1046.5)):
        s = np.clip(t - start, 0, None)
        on = t >= start
        bell = (np.sin(2 * np.pi * frequency * s) + 0.4 * np.sin(2 * np.pi * 2.76 * frequency * s)
                * np.exp(-6 * s))
        signal += np.where(on, bell * np.exp(-3.2 * s) * np.minimum(s / 0.004, 1), 0)
    signal *= 0.6 / np.abs(signal).max()
    with wave.open(str(path), "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes((signal * 32767).astype("<i2").tobytes())


def main() -> None:
    for folder in ("textures", "meshes", "sound"):
        (HERE / folder).mkdir(exist_ok=True)
    checker(HERE / "textures" / "checker.png")
    die_texture(HERE / "meshes" / "die.png")
    die_mesh(HERE / "meshes" / "die.obj", HERE / "meshes" / "die.mtl")
    chime(HERE / "sound" / "chime.wav")


if __name__ == "__main__":
    main()
