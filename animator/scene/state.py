"""FrameState: everything the renderer needs to draw one frame, and nothing of time.

The timeline produces one per frame time; the renderer consumes it. Arrays are plain
numpy; colors are in the renderer's working space (linear light for `srgb` encoding,
the storyboard's numbers as they are for `linear`), lights' colors not yet multiplied
by intensity. Only objects drawn at this time appear in `objects` (not the hidden, the
scaled to nothing, the empties), so their indices change as objects hide and show:
look one up by name with `object(name)`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from animator import properties


@dataclass(frozen=True)
class CameraState:
    position: np.ndarray  # (3,) world
    target: np.ndarray  # (3,) the world point looked at
    up: np.ndarray  # (3,)
    fov: float  # vertical, degrees (perspective)
    near: float
    far: float
    projection: str  # perspective | orthographic
    height: float  # orthographic view height in scene units


def _state(name: str, owner: str, doc: str) -> type:
    """A frozen dataclass of this module with a field per value of `owner` a frame
    state holds (animator.properties.state_fields), each defaulting to the property's
    default, so a keyable light or material property added there is a field here."""
    return properties.record(name, owner, __name__, doc, only=properties.state_fields(owner),
                             arrays=True)


#: One light: type (directional | point | spot), direction ((3,) unit, the way the light
#: travels), position ((3,) world), color ((3,) working space, not yet multiplied by
#: intensity), intensity, range, inner_angle and outer_angle (a spot's, degrees),
#: shadows, and every other light property of animator.properties.
LightState = _state("LightState", "light", "One light of a frame.")
#: One material: color ((3,) working space), diffuse, specular, shininess, shading
#: (wireframe | hidden-line | flat | gouraud | phong | blinn-phong), emission ((3,)
#: working space), emission_strength, texture (a
#: scene.texture.Texture or None), texture_offset and texture_repeat ((2,) float64:
#: the texel at uv * repeat + offset), and every other material property of
#: animator.properties.
MaterialState = _state("MaterialState", "material", "One material of a frame.")


@dataclass(frozen=True, eq=False)
class ObjectState:
    """One visible object: its render mesh in object space and its world matrix.

    `vertices`/`faces`/`vertex_normals` are the render mesh (split along creases
    sharper than the object's `smooth` angle), so Gouraud and Phong can use
    `vertex_normals` as they are. `edges` are the topology mesh's unique edges, as
    index pairs into `vertices`, each shared edge once: what wireframe draws.
    `uvs` are the render vertices' texture coordinates (the render mesh is split along
    UV seams too, so a vertex has one UV). `face_edges`, when given, names each face's three edges (corners 0-1, 1-2, 2-0) as
    rows of `edges`, -1 for one that is not there; a wireframe under `cull: back`
    draws the edges of its front faces only. When it is None the renderer works it
    out, taking vertices at the same position for one topology vertex.
    """

    name: str
    world: np.ndarray  # (4, 4) float64, object -> world (parents applied)
    vertices: np.ndarray  # (N, 3) float64
    faces: np.ndarray  # (M, 3) int32, counter-clockwise seen from outside
    vertex_normals: np.ndarray  # (N, 3) float64, unit, object space
    edges: np.ndarray  # (E, 2) int32
    material: MaterialState
    face_edges: np.ndarray | None = None  # (M, 3) int32 rows of `edges`, -1: none
    # (N, 2) float64 per render vertex: OpenGL's UV space, (0, 0) the image's
    # bottom-left; None when the mesh has none (then a texture is not sampled)
    uvs: np.ndarray | None = None
    cast_shadows: bool = True  # drawn into the shadow maps
    receive_shadows: bool = True  # darkened where a shadow map says it is shadowed
    # its vertices a blend of morph targets at this frame's weights (new arrays every
    # frame the weights move): the renderer then works out nothing it would keep per
    # vertex array (the shadow pass takes it as a caster that may shadow itself)
    deformed: bool = False


@dataclass(frozen=True, eq=False)
class FrameState:
    size: tuple[int, int]  # (width, height) of the output image
    background: np.ndarray  # (3,) working space
    ambient: float
    cull: str  # back | none
    antialias: int
    encoding: str  # srgb | linear
    tone: str  # radiometric | printer
    line_color: np.ndarray | None  # (3,) working space; None: each material's color
    camera: CameraState  # the live camera's
    lights: tuple[LightState, ...]
    objects: tuple[ObjectState, ...]  # the objects drawn at this time
    # output.background: transparent: the renderer gives (H, W, 4) straight alpha
    # from coverage, `background` then only fills what alpha 0 hides
    transparent: bool = False
    dither: bool = False  # render.dither, resolved (true under srgb by default)
    shadow_map_size: int = 2048  # texels along a shadow map's side (render.shadows)
    shadow_softness: float = 1.0  # the shadow filter's radius in texels (0: hard)
    # every shading any material of the storyboard takes at any time (None: not known,
    # any): the renderer compiles its kernels once for all of them, not again for a
    # frame that brings one the frames before it did not have
    shadings: frozenset[str] | None = None

    def object(self, name: str) -> ObjectState:
        """The drawn object called `name`; KeyError if it is not drawn at this time
        (hidden, scaled to nothing, an empty, or no such object)."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        drawn = ", ".join(o.name for o in self.objects) or "none"
        raise KeyError(f"object '{name}' is not drawn at this time (hidden, scaled to "
                       f"nothing, an empty, or not an object); drawn: {drawn}")
