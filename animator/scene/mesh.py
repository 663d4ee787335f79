"""Render meshes: the topology mesh split along creases and UV seams, with normals.

The topology mesh (shared vertices and edges, as loaded) is what morphs blend and
what wireframes draw, each shared edge once. The render mesh gives every face
corner the vertex of its smoothing fan and its UV: corners around a vertex are joined
across an edge whose two faces meet at no more than the crease angle (a fan), and a
fan is split further where its corners' UVs differ (a seam: the texture jumps there,
the shading does not). So a cube keeps its six flat faces under Gouraud while a sphere
is smooth, and a sphere's seam is split for its texture without a seam in its light.
Vertex normals average the face normals of a fan weighted by the corner angles, as
trimesh weights them; a mesh file's own normals (when they are used) are taken per
corner instead, and corners with different normals are different render vertices.

Splitting needs trimesh's adjacency and scipy's connected components; a split once
made is kept on disk (scene/mesh_cache.py, keyed by the mesh's arrays and the crease
angle), so a warm run imports neither.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import hashlib

import numpy as np

from animator.scene.mesh_cache import ArrayCache

_TOL_ZERO = np.finfo(np.float64).resolution * 100  # trimesh.util's zero
_TOL_MERGE = 1e-8  # trimesh.constants.tol.merge


@dataclass(frozen=True, eq=False)
class RenderMesh:
    """A topology mesh prepared for drawing (plain arrays, so it pickles)."""

    topo_faces: np.ndarray  # (M, 3) int64, into the topology vertices
    corner_vertex: np.ndarray  # (M*3,) int64: face corner -> render vertex
    render_to_topo: np.ndarray  # (N,) int64: render vertex -> topology vertex
    faces: np.ndarray  # (M, 3) int32, into the render vertices
    edges: np.ndarray  # (E, 2) int32, topology's unique edges, into render vertices
    face_edges: np.ndarray  # (M, 3) int32: the rows of `edges` of face corners 01, 12, 20
    # smoothing fans (the vertices whose normals are averaged): corner -> fan, and
    # render vertex -> fan; a fan is several render vertices where a UV seam runs
    corner_fan: np.ndarray | None = None  # (M*3,) int64
    render_to_fan: np.ndarray | None = None  # (N,) int64
    uvs: np.ndarray | None = None  # (N, 2) float64 per render vertex, or None
    # (N, 3) float64 unit: the mesh file's normals per render vertex, when used
    file_normals: np.ndarray | None = None

    @property
    def vertex_count(self) -> int:
        return len(self.render_to_topo)

    def positions(self, topo_vertices: np.ndarray) -> np.ndarray:
        """Render-vertex positions for (possibly morphed) topology vertices."""
        return np.ascontiguousarray(topo_vertices[self.render_to_topo], dtype=np.float64)

    def per_vertex(self, corner_values: np.ndarray) -> np.ndarray:
        """(M, 3, k) values per face corner -> (N, k) per render vertex (the first
        corner of each; corners of one render vertex agree by construction)."""
        flat = np.asarray(corner_values, dtype=np.float64).reshape(len(self.corner_vertex), -1)
        out = np.empty((self.vertex_count, flat.shape[1]))
        out[self.corner_vertex[::-1]] = flat[::-1]
        return out

    def normals(self, topo_vertices: np.ndarray) -> np.ndarray:
        """Unit render-vertex normals: angle-weighted face normals of each fan."""
        fans = self.corner_fan if self.corner_fan is not None else self.corner_vertex
        count = (int(self.render_to_fan.max()) + 1 if self.render_to_fan is not None
                 and len(self.render_to_fan) else self.vertex_count)
        tris = topo_vertices[self.topo_faces]
        face_normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        lengths = np.linalg.norm(face_normals, axis=1, keepdims=True)
        face_normals = np.divide(face_normals, lengths, out=np.zeros_like(face_normals),
                                 where=lengths > 0)
        angles = np.nan_to_num(corner_angles(tris)).reshape(-1)
        weighted = np.repeat(face_normals, 3, axis=0) * angles[:, None]
        sums = np.zeros((count, 3))
        for axis in range(3):
            sums[:, axis] = np.bincount(fans, weights=weighted[:, axis], minlength=count)
        if self.render_to_fan is not None:
            sums = sums[self.render_to_fan]
        lengths = np.linalg.norm(sums, axis=1, keepdims=True)
        fallback = np.array([0.0, 1.0, 0.0])
        return np.where(lengths > 1e-300, sums / np.maximum(lengths, 1e-300), fallback)


def _unitize(vectors: np.ndarray) -> np.ndarray:
    """Rows made unit length, zero rows left as they are (trimesh.util.unitize)."""
    norm = np.sqrt(np.dot(vectors * vectors, [1.0] * vectors.shape[1]))
    valid = norm > _TOL_ZERO
    norm[valid] **= -1
    return vectors * norm.reshape((-1, 1))


def corner_angles(triangles: np.ndarray) -> np.ndarray:
    """(M, 3) the angle at each corner of (M, 3, 3) triangles, in radians; 0 for every
    corner of a degenerate triangle. The same arithmetic as trimesh.triangles.angles,
    so the same bits, without importing trimesh for it."""
    triangles = np.asanyarray(triangles, dtype=np.float64)
    u = _unitize(triangles[:, 1] - triangles[:, 0])
    v = _unitize(triangles[:, 2] - triangles[:, 0])
    w = _unitize(triangles[:, 2] - triangles[:, 1])
    result = np.zeros((len(triangles), 3), dtype=np.float64)
    result[:, 0] = np.arccos(np.clip(np.dot(u * v, [1.0] * 3), -1, 1))
    result[:, 1] = np.arccos(np.clip(np.dot(-u * w, [1.0] * 3), -1, 1))
    result[:, 2] = np.pi - result[:, 0] - result[:, 1]
    result[(result < _TOL_MERGE).any(axis=1), :] = 0.0
    return result


def _first_appearance(labels: np.ndarray) -> np.ndarray:
    """Labels renumbered 0, 1, ... in order of first appearance (stable output)."""
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True, axis=0)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank[inverse.reshape(-1)].astype(np.int64)


def _bits(values: np.ndarray, corners: int) -> np.ndarray:
    """Float values per corner as int64 bit patterns (exact equality, -0.0 == 0.0)."""
    flat = np.ascontiguousarray(np.asarray(values, dtype=np.float64).reshape(corners, -1)
                                + 0.0)
    return flat.view(np.int64)


#: where build_render_mesh keeps its splits: keyed by this module's source
RENDER_MESHES = ArrayCache("render", [__file__])
_SPLIT = ("corner_vertex", "render_to_topo", "render_to_fan", "corner_fan", "edges",
          "face_edges")


def _arrays_key(vertices, faces, crease_degrees, corner_uvs, corner_normals) -> str:
    """A digest of everything a split depends on (shapes, dtypes and bytes)."""
    h = hashlib.sha256(repr(float(crease_degrees)).encode())
    for a in (vertices, faces, corner_uvs, corner_normals):
        if a is None:
            h.update(b"none")
            continue
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.data)
    return h.hexdigest()


def build_render_mesh(vertices: np.ndarray, faces: np.ndarray, crease_degrees: float,
                      corner_uvs: np.ndarray | None = None,
                      corner_normals: np.ndarray | None = None, *,
                      cache: bool = True) -> RenderMesh:
    """Split a topology mesh along edges sharper than `crease_degrees` (180: none) and
    along UV seams (`corner_uvs`, (M, 3, 2), where corners of a vertex differ). With
    `corner_normals` ((M, 3, 3), a mesh file's own) those are the normals: corners are
    split where they differ, and the crease angle is not used. The split is read from
    the disk cache when it was made before (`cache=False`: made here, not kept)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if not cache:
        render = _split(vertices, faces, crease_degrees, corner_uvs, corner_normals)
        return _with_corner_values(render, corner_uvs, corner_normals)
    key = _arrays_key(vertices, faces, crease_degrees, corner_uvs, corner_normals)
    stored = RENDER_MESHES.load(key)
    render = _from_stored(stored, faces, len(vertices)) if stored is not None else None
    if render is None:
        render = _split(vertices, faces, crease_degrees, corner_uvs, corner_normals)
        RENDER_MESHES.store(key, {name: getattr(render, name) for name in _SPLIT})
    return _with_corner_values(render, corner_uvs, corner_normals)


def _from_stored(stored: dict, faces: np.ndarray, vertex_count: int) -> RenderMesh | None:
    """A RenderMesh from a cache entry, or None when the entry does not fit the mesh."""
    m = len(faces)
    try:
        a = {name: np.ascontiguousarray(stored[name]) for name in _SPLIT}
    except KeyError:
        return None
    n = len(a["render_to_topo"])
    fits = (a["corner_vertex"].shape == (m * 3,) and a["corner_fan"].shape == (m * 3,)
            and a["render_to_fan"].shape == (n,) and a["face_edges"].shape == (m, 3)
            and a["edges"].ndim == 2 and a["edges"].shape[1:] == (2,)
            and all(a[k].dtype == np.int64 for k in ("corner_vertex", "render_to_topo",
                                                     "render_to_fan", "corner_fan"))
            and a["edges"].dtype == np.int32 and a["face_edges"].dtype == np.int32
            and (m == 0 or (a["corner_vertex"].min() >= 0 and a["corner_vertex"].max() < n
                            and a["render_to_topo"].min() >= 0
                            and a["render_to_topo"].max() < vertex_count
                            and a["edges"].min(initial=0) >= 0
                            and a["edges"].max(initial=0) < n
                            and a["face_edges"].min() >= 0
                            and a["face_edges"].max() < len(a["edges"]))))
    if not fits:
        return None
    return RenderMesh(topo_faces=faces, faces=a["corner_vertex"].reshape(m, 3).astype(np.int32),
                      **a)


def _split(vertices: np.ndarray, faces: np.ndarray, crease_degrees: float,
           corner_uvs: np.ndarray | None,
           corner_normals: np.ndarray | None) -> RenderMesh:
    """The split itself (trimesh's adjacency, scipy's components)."""
    import trimesh
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False, validate=False)
    m = len(faces)
    corners = m * 3
    if corner_normals is not None:
        fans = faces.reshape(-1)  # no averaging: a fan is a topology vertex
        corner_fan = _first_appearance(fans)
    else:
        pairs = mesh.face_adjacency  # (P, 2) faces sharing an edge
        shared = mesh.face_adjacency_edges  # (P, 2) the two vertices of that edge
        angles = mesh.face_adjacency_angles  # (P,) radians between the face normals
        smooth = angles <= np.radians(crease_degrees) + 1e-9
        pairs, shared = pairs[smooth], shared[smooth]
        rows, cols = [], []
        for side in range(2):  # join the corners of both faces at each shared vertex
            v = shared[:, side]
            ka = np.argmax(faces[pairs[:, 0]] == v[:, None], axis=1)
            kb = np.argmax(faces[pairs[:, 1]] == v[:, None], axis=1)
            rows.append(pairs[:, 0] * 3 + ka)
            cols.append(pairs[:, 1] * 3 + kb)
        rows = np.concatenate(rows) if rows else np.zeros(0, np.int64)
        cols = np.concatenate(cols) if cols else np.zeros(0, np.int64)
        graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(corners, corners))
        _, labels = connected_components(graph, directed=False)
        # number fans in order of first appearance, so output is stable
        corner_fan = _first_appearance(labels)
    key = [corner_fan[:, None]]
    if corner_uvs is not None:
        key.append(_bits(corner_uvs, corners))
    if corner_normals is not None:
        key.append(_bits(corner_normals, corners))
    corner_vertex = (corner_fan if len(key) == 1 else
                     _first_appearance(np.concatenate(key, axis=1)))
    count = int(corner_vertex.max()) + 1 if corners else 0
    render_to_topo = np.empty(count, dtype=np.int64)
    render_to_topo[corner_vertex] = faces.reshape(-1)
    render_to_fan = np.empty(count, dtype=np.int64)
    render_to_fan[corner_vertex] = corner_fan
    # wireframe edges: each topology edge once, at one render copy of each vertex
    representative = np.zeros(len(vertices), dtype=np.int64)
    representative[faces.reshape(-1)[::-1]] = corner_vertex[::-1]
    edges = representative[mesh.edges_unique].astype(np.int32)
    # which edges each face has (for wireframes that cull back faces)
    face_edges = np.asarray(mesh.faces_unique_edges, dtype=np.int32).reshape(m, 3)
    return RenderMesh(
        topo_faces=faces,
        corner_vertex=corner_vertex,
        render_to_topo=render_to_topo,
        faces=corner_vertex.reshape(m, 3).astype(np.int32),
        edges=np.ascontiguousarray(edges),
        face_edges=np.ascontiguousarray(face_edges),
        corner_fan=corner_fan,
        render_to_fan=render_to_fan,
    )


def _with_corner_values(render: RenderMesh, corner_uvs, corner_normals) -> RenderMesh:
    uvs = render.per_vertex(corner_uvs) if corner_uvs is not None else None
    normals = render.per_vertex(corner_normals) if corner_normals is not None else None
    return replace(render, uvs=uvs, file_normals=normals)
