"""The baseline: the same FrameStates drawn by Mesa's software OpenGL (llvmpipe) through
moderngl's headless EGL context, with an equivalent per-pixel Phong shader.

    python benchmarks/llvmpipe.py          # ms per frame of the benchmark scenes

What it draws matches the renderer: the same vertices, normals and faces (all objects of
a scene in one vertex buffer, uploaded once: the most favourable case for OpenGL), the
same camera matrix, back faces culled, a depth test, and in the fragment shader the
formula of animator.render.shading for directional lights (Phong reflection vector,
ambient, clamped), the sRGB curve, 8-bit output. A frame is timed from the draw call to
its pixels in a numpy array (glReadPixels), as `render` hands back an array.

Needs the `bench` extra (moderngl) and EGL with Mesa (Debian: libegl1, libgl1-mesa-dri,
libegl-mesa0). `available()` says why not when it cannot run.
"""
from __future__ import annotations

import statistics
import time

import numpy as np

from animator.render.camera import eye_for
from animator.scene.state import FrameState

VERTEX = """
#version 330
uniform mat4 view_proj;
in vec3 in_pos;
in vec3 in_nrm;
out vec3 v_pos;
out vec3 v_nrm;
void main() {
    v_pos = in_pos;
    v_nrm = in_nrm;
    gl_Position = view_proj * vec4(in_pos, 1.0);
}
"""

FRAGMENT = """
#version 330
uniform vec3 eye;
uniform vec3 light_dir;   // unit, the way the light travels
uniform vec3 light_col;
uniform vec3 color;
uniform float kd;
uniform float ks;
uniform float shininess;
uniform float ambient;
in vec3 v_pos;
in vec3 v_nrm;
out vec4 frag;
vec3 srgb(vec3 x) {
    x = clamp(x, 0.0, 1.0);
    return mix(12.92 * x, 1.055 * pow(x, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, x));
}
void main() {
    vec3 N = normalize(v_nrm);
    vec3 V = normalize(eye - v_pos);
    float ndl = dot(N, light_dir);
    float diff = max(-ndl, 0.0);
    vec3 R = light_dir - 2.0 * ndl * N;
    float spec = diff > 0.0 ? pow(max(dot(R, V), 0.0), shininess) : 0.0;
    vec3 I = color * kd * (ambient + (1.0 - ambient) * diff * light_col) + ks * spec * light_col;
    frag = vec4(srgb(I), 1.0);
}
"""


def available() -> str | None:
    """None if the baseline can run here, else why not."""
    try:
        import moderngl
    except ImportError:
        return "moderngl is not installed (pip install 'animator[bench]')"
    try:
        ctx = moderngl.create_standalone_context(backend="egl")
    except Exception as err:  # no libEGL, no Mesa driver, no device
        return f"no headless EGL context ({type(err).__name__}: {err})"
    renderer = ctx.info.get("GL_RENDERER", "?")
    ctx.release()
    if "llvmpipe" not in renderer.lower():
        return f"EGL gives {renderer!r}, not Mesa llvmpipe"
    return None


class Baseline:
    """One EGL context; `time(state, runs)` gives the median ms per frame."""

    def __init__(self) -> None:
        import moderngl

        self.ctx = moderngl.create_standalone_context(backend="egl")
        self.prog = self.ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
        self.renderer = self.ctx.info["GL_RENDERER"]

    def _setup(self, state: FrameState):
        ctx = self.ctx
        w, h = int(state.size[0]), int(state.size[1])
        pos, nrm, idx, base = [], [], [], 0
        for o in state.objects:
            world = np.asarray(o.world, np.float64)
            v = np.asarray(o.vertices, np.float64) @ world[:3, :3].T + world[:3, 3]
            nm = np.linalg.inv(world[:3, :3]).T
            n = np.asarray(o.vertex_normals, np.float64) @ nm.T
            pos.append(v)
            nrm.append(n)
            idx.append(np.asarray(o.faces, np.int64) + base)
            base += len(v)
        data = np.hstack([np.vstack(pos), np.vstack(nrm)]).astype("f4")
        vbo = ctx.buffer(data.tobytes())
        ibo = ctx.buffer(np.vstack(idx).astype("i4").tobytes())
        vao = ctx.vertex_array(self.prog, [(vbo, "3f 3f", "in_pos", "in_nrm")], ibo)
        fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer((w, h), 4)],
                              depth_attachment=ctx.depth_renderbuffer((w, h)))
        eye = eye_for(state.camera, w, h)
        mat = state.objects[0].material
        light = state.lights[0]
        d = np.asarray(light.direction, np.float64)
        # OpenGL's window y runs up: flip it so the picture matches ours row for row
        flip = np.diag([1.0, -1.0, 1.0, 1.0])
        uniforms = {
            "view_proj": (flip @ eye.view_proj).T.astype("f4").tobytes(),
            "eye": tuple(eye.position), "light_dir": tuple(d / np.linalg.norm(d)),
            "light_col": tuple(np.asarray(light.color) * light.intensity),
            "color": tuple(mat.color), "kd": mat.diffuse, "ks": mat.specular,
            "shininess": mat.shininess, "ambient": state.ambient,
        }
        for name, value in uniforms.items():
            if isinstance(value, bytes):
                self.prog[name].write(value)
            else:
                self.prog[name].value = value
        out = np.empty((h, w, 4), np.uint8)
        return vao, fbo, out, (vbo, ibo)

    def draw(self, state: FrameState, setup) -> np.ndarray:
        import moderngl

        vao, fbo, out, _ = setup
        ctx = self.ctx
        fbo.use()
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        # our y flip mirrors the winding: what faces the eye is clockwise on the window
        ctx.front_face = "cw"
        fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        vao.render(moderngl.TRIANGLES)
        fbo.read_into(out, components=4)
        return out

    def time(self, state: FrameState, runs: int) -> tuple[float, np.ndarray]:
        setup = self._setup(state)
        self.draw(state, setup)  # warm-up: shader compile, first allocation
        times = []
        for _ in range(runs):
            t0 = time.perf_counter()
            image = self.draw(state, setup)
            times.append(time.perf_counter() - t0)
        vao, fbo, _, bufs = setup
        rgb = image[..., :3].copy()
        vao.release()
        fbo.release()
        for b in bufs:
            b.release()
        return 1e3 * statistics.median(times), rgb


def main() -> None:
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from frame_scenes import build_scenes

    why = available()
    if why:
        print(f"llvmpipe baseline skipped: {why}")
        return
    base = Baseline()
    print(base.renderer)
    for name, state in build_scenes().items():
        ms, _ = base.time(state, 15)
        print(f"{name:12s} {ms:7.2f} ms")


if __name__ == "__main__":
    main()
