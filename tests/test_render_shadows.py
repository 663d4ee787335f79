"""Shadow maps against the mathematics: a sphere over a floor under each kind of light,
checked pixel by pixel against a ray cast written here; no acne on a plane lit at a
grazing 80 degrees; a cube map without seams; the filter's softness; who casts and who
receives."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh

from animator.render import render, render_buffers
from builders import camera, directional, frame, material, obj, point_light, spot_light

SIZE = (320, 240)
CAM = dict(position=(0.0, 4.5, 5.0), target=(0.0, 0.0, -0.3), fov=45.0)
CENTER, RADIUS = np.array([0.0, 0.9, 0.0]), 0.5
LIGHTS = {
    "directional": lambda **kw: directional((0.4, -1.0, 0.3), **kw),
    "spot": lambda **kw: spot_light((0.6, 3.0, 0.4), (-0.2, -1.0, -0.1), inner=20, outer=50,
                                    **kw),
    "point": lambda **kw: point_light((0.7, 2.4, 0.5), **kw),
}


def plane(half: float = 3.0, cells: int = 1) -> trimesh.Trimesh:
    """The square [-half, half]^2 of the XZ plane facing +Y, cells x cells squares."""
    t = np.linspace(-half, half, cells + 1)
    x, z = np.meshgrid(t, t, indexing="ij")
    v = np.column_stack([x.ravel(), np.zeros(x.size), z.ravel()])
    f = []
    for i in range(cells):
        for j in range(cells):
            a, b = i * (cells + 1) + j, (i + 1) * (cells + 1) + j
            f += [[a, a + 1, b + 1], [a, b + 1, b]]
    return trimesh.Trimesh(v, np.array(f), process=False)


def translate(p) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = p
    return m


def scene(light, shading="phong", softness=0.0, map_size=2048, floor_cells=1, **kw):
    white = material(shading, diffuse=1.0)
    floor = obj(plane(cells=floor_cells), white, name="floor")
    ball = obj(trimesh.creation.icosphere(5, RADIUS), material(shading, (0.9, 0.4, 0.3)),
               world=translate(CENTER), name="ball")
    return frame([floor, ball], size=SIZE, lights=[light] if light is not None else [],
                 cam=camera(**CAM), shadow_map_size=map_size, shadow_softness=softness, **kw)


def pixel_rays(cam: dict, size) -> tuple[np.ndarray, np.ndarray]:
    """The eye and the unit ray through every pixel center, (H, W, 3)."""
    w, h = size
    eye = np.array(cam["position"], float)
    f = np.array(cam["target"], float) - eye
    f /= np.linalg.norm(f)
    right = np.cross(f, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, f)
    t = np.tan(np.radians(cam["fov"]) / 2)
    x = ((np.arange(w) + 0.5) * 2 / w - 1) * t * w / h
    y = (1 - (np.arange(h) + 0.5) * 2 / h) * t
    d = f + x[None, :, None] * right + y[:, None, None] * up
    return eye, d / np.linalg.norm(d, axis=2, keepdims=True)


def floor_points(cam: dict, size) -> np.ndarray:
    """Where each pixel's ray meets the plane y = 0 (NaN where it does not)."""
    eye, d = pixel_rays(cam, size)
    t = -eye[1] / d[..., 1]
    p = eye + t[..., None] * d
    p[(t <= 0) | (np.abs(p[..., 0]) > 3) | (np.abs(p[..., 2]) > 3)] = np.nan
    return p


def hits_ball(p: np.ndarray, toward: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """Whether the segment p + s toward (s in (0, limit)) passes through the ball."""
    m = CENTER - p
    s = np.clip((m * toward).sum(-1), 0.0, limit)
    closest = p + s[..., None] * toward - CENTER
    return np.linalg.norm(closest, axis=-1) < RADIUS


def ray_cast_shadow(light, points: np.ndarray) -> np.ndarray:
    """Which floor points the ball hides from the light."""
    if light.type == "directional":
        toward = -np.broadcast_to(light.direction, points.shape)
        limit = np.full(points.shape[:-1], np.inf)
    else:
        to = light.position - points
        limit = np.linalg.norm(to, axis=-1)
        toward = to / limit[..., None]
    return hits_ball(points, toward, limit)


def floor_pixels(state) -> np.ndarray:
    b = render_buffers(state)
    f0, f1 = b.object_faces[0]
    face = np.where(b.ids >= 0, b.face_of[np.maximum(b.ids, 0)], -1)
    return (face >= f0) & (face < f1)


def levels(image) -> np.ndarray:
    return image[..., 0].astype(int)  # the floor is white: any channel


@pytest.mark.parametrize("shading", ["phong", "flat", "gouraud"])
@pytest.mark.parametrize("kind", list(LIGHTS))
def test_shadowed_floor_pixels_are_the_ray_cast_shadow(kind, shading):
    light = LIGHTS[kind](shadows=True)
    cells = 24 if shading == "gouraud" else 1  # vertices inside the spot's cone
    state = scene(light, shading, floor_cells=cells)
    lit = levels(render(scene(dataclasses.replace(light, shadows=False), shading,
                              floor_cells=cells)))
    ambient = levels(render(scene(None, shading, floor_cells=cells)))
    shadowed = levels(render(state))
    points = floor_points(CAM, SIZE)
    # the floor pixels the light lights clearly (not outside a spot's cone, not grazing)
    considered = floor_pixels(state) & ~np.isnan(points[..., 0]) & (lit - ambient >= 12)
    assert considered.sum() > 20000
    expected = ray_cast_shadow(light, points) & considered
    got = (shadowed < lit - 2) & considered
    assert expected.sum() > 1000  # the shadow is there to be found
    wrong = (got != expected) & considered
    assert wrong.sum() <= 0.01 * considered.sum(), (wrong.sum(), considered.sum())
    assert abs(int(got.sum()) - int(expected.sum())) <= 0.03 * expected.sum()
    # a shadowed pixel gets the ambient share only
    assert np.abs(shadowed[got & expected] - ambient[got & expected]).max() <= 1


@pytest.mark.parametrize("shading", ["phong", "blinn-phong", "flat", "gouraud"])
@pytest.mark.parametrize("softness", [0.0, 1.0, 3.0])
@pytest.mark.parametrize("kind", ["directional", "point"])
def test_a_plane_lit_at_a_grazing_80_degrees_does_not_shadow_itself(kind, softness, shading):
    a = np.radians(80.0)
    if kind == "directional":
        light = directional((np.sin(a), -np.cos(a), 0.0), shadows=True)
    else:  # 80 degrees from the normal at the plane's center, steeper at its far side
        light = point_light((-0.5 / np.tan(np.pi / 2 - a), 0.5, 0.0), range_=20.0,
                            shadows=True)
    white = material(shading, diffuse=1.0, specular=0.3)
    floor = obj(plane(2.0, cells=8), white, name="floor")
    cam = camera(position=(0.0, 5.0, 3.0), target=(0.0, 0.0, 0.0), fov=50.0)
    state = frame([floor], size=SIZE, lights=[light], cam=cam, shadow_softness=softness)
    with_maps = render(state).astype(int)
    without = render(dataclasses.replace(state, lights=(
        dataclasses.replace(light, shadows=False),))).astype(int)
    assert (without > 80).any()  # lit
    # phong is the very same arithmetic; flat and gouraud add the light's share to the
    # rest in another order (at most a level of rounding)
    if shading in ("phong", "blinn-phong"):
        assert (with_maps == without).all()
    else:
        assert np.abs(with_maps - without).max() <= 1
        assert (with_maps < without - 1).sum() == 0


def test_softness_widens_the_penumbra_monotonically():
    light = directional((0.4, -1.0, 0.3), shadows=True)
    lit = levels(render(scene(dataclasses.replace(light, shadows=False))))
    dark = levels(render(scene(None)))
    widths, masses = [], []
    for softness in (0.0, 1.0, 2.0, 4.0):
        img = levels(render(scene(light, softness=softness, map_size=256)))
        between = (img < lit - 2) & (img > dark + 2)
        widths.append(int(between.sum()))
        masses.append(float(((lit - img) / np.maximum(lit - dark, 1)).clip(0, 1).sum()))
    assert widths == sorted(widths) and len(set(widths)) == 4, widths
    assert widths[0] < 0.05 * widths[-1]
    # the filter moves the shadow's edge, it does not add or remove darkness
    assert max(masses) < 1.1 * min(masses), masses


def inward_box(size: float) -> trimesh.Trimesh:
    """A closed box seen from inside: its faces (and normals) turned inward."""
    box = trimesh.creation.box((size, size, size))
    return trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False)


ROOM_VIEWS = [((3.5, 3.0, 3.5), (-5.0, -5.0, -5.0)), ((-3.0, -2.0, 3.5), (5.0, 5.0, -5.0)),
              ((0.5, 0.3, 0.2), (0.0, 5.0, 0.0)), ((0.3, 0.2, -0.4), (5.0, -5.0, 5.0))]


@pytest.mark.parametrize("view", ROOM_VIEWS)
def test_a_point_light_shut_in_a_box_lights_nothing_outside_it(view):
    """The cube map's six faces meet without seams: no lit crack anywhere on the walls
    of the room around the closed lamp (every face boundary of the cube crosses them)."""
    lamp = point_light((0.0, 0.0, 0.0), range_=50.0, intensity=3.0, shadows=True)
    walls = obj(inward_box(10.0), material("phong", diffuse=1.0), name="room")
    housing = obj(trimesh.creation.box((0.4, 0.4, 0.4)), material("phong", diffuse=1.0),
                  name="lamp")
    cam = camera(position=view[0], target=view[1], fov=90.0)
    for softness in (0.0, 1.0, 4.0):
        state = frame([walls, housing], size=SIZE, lights=[lamp], cam=cam, cull="none",
                      shadow_softness=softness, shadow_map_size=512)
        img = levels(render(state))
        room = floor_pixels(state)  # the room's pixels (its faces come first)
        assert room.sum() > 10000
        assert (img[room] == 64).all(), np.unique(img[room], return_counts=True)


@pytest.mark.parametrize("view", ROOM_VIEWS[:2])
def test_a_point_light_in_a_closed_room_lights_every_wall_as_without_shadows(view):
    """No acne and no dark seam on the walls, however the cube's faces cross them; only
    along the room's own (concave) edges may the filter, reaching round the corner,
    find the other wall: within a texel of them (up to 0.08 units, at the far corners)."""
    lamp = point_light((0.5, -0.3, 0.2), range_=8.0, shadows=True)
    walls = obj(inward_box(10.0), material("phong", diffuse=1.0), name="room")
    cam = camera(position=view[0], target=view[1], fov=90.0)
    state = frame([walls], size=SIZE, lights=[lamp], cam=cam, shadow_map_size=512)
    plain = dataclasses.replace(state, lights=(dataclasses.replace(lamp, shadows=False),))
    differ = (render(state) != render(plain)).any(axis=2)
    # the wall point of each pixel: along its ray to the box's inside
    eye, d = pixel_rays(dict(position=view[0], target=view[1], fov=90.0), SIZE)
    t = ((np.sign(d) * 5.0 - eye) / d).min(axis=2)
    p = eye + t[..., None] * d
    near_edge = (np.sort(5.0 - np.abs(p), axis=2)[..., 1] < 0.08)
    assert differ.sum() < 200 and not (differ & ~near_edge).any()


def test_who_casts_and_who_receives():
    light = directional((0.4, -1.0, 0.3), shadows=True)
    base = scene(light)
    lit = render(scene(dataclasses.replace(light, shadows=False)))
    shadowed = render(base)
    assert (shadowed != lit).any()
    floor, ball = base.objects
    for objects in ([floor, dataclasses.replace(ball, cast_shadows=False)],
                    [dataclasses.replace(floor, receive_shadows=False), ball],
                    [floor, dataclasses.replace(ball, material=dataclasses.replace(
                        ball.material, shading="hidden-line"))],
                    [floor, dataclasses.replace(ball, material=dataclasses.replace(
                        ball.material, shading="wireframe"))]):
        state = dataclasses.replace(base, objects=tuple(objects))
        plain = dataclasses.replace(state, lights=(dataclasses.replace(light, shadows=False),))
        floor_px = floor_pixels(state)
        assert (render(state)[floor_px] == render(plain)[floor_px]).all()


def test_the_ball_shadows_itself_and_a_receiver_keeps_its_emission():
    light = directional((0.4, -1.0, 0.3), shadows=True)
    glow = material("phong", diffuse=1.0, emission=(0.1, 0.2, 0.3), emission_strength=1.0)
    state = scene(light)
    floor = dataclasses.replace(state.objects[0], material=glow)
    state = dataclasses.replace(state, objects=(floor, state.objects[1]))
    ambient = render(dataclasses.replace(state, lights=()))
    img = render(state)
    points = floor_points(CAM, SIZE)
    inside = ray_cast_shadow(light, points) & floor_pixels(state)
    # deep in the shadow: the ambient share and the emission, as with no light at all
    core = inside & (np.roll(inside, 3, 0) & np.roll(inside, -3, 0) & np.roll(inside, 3, 1)
                     & np.roll(inside, -3, 1))
    assert core.sum() > 500
    assert (np.abs(img[core].astype(int) - ambient[core].astype(int)) <= 1).all()


@pytest.mark.parametrize("kind", list(LIGHTS))
def test_a_floor_under_everything_is_not_drawn_into_the_maps_and_the_picture_stays(
        kind, monkeypatch):
    """The floor can shadow nothing (every other receiver is on the light's side of it):
    it is left out of the maps (fewer texels, its tiles empty for the lookups), and the
    picture is the one the maps with the floor in them give."""
    from animator.render import shadows

    state = scene(LIGHTS[kind](shadows=True), softness=1.0)
    told = []
    real = shadows._can_shadow

    def spy(*args):
        told.append(real(*args).tolist())
        return real(*args)

    monkeypatch.setattr(shadows, "_can_shadow", spy)
    left_out = render(state)
    assert told == [[False, True]]  # floor, ball
    monkeypatch.setattr(shadows, "_can_shadow", lambda *a: np.ones(len(a[2]), bool))
    drawn = render(state)
    assert (levels(left_out) != levels(render(scene(None)))).any()  # lit, and shadowed
    assert np.abs(left_out.astype(int) - drawn.astype(int)).max() <= 1
    assert (left_out != drawn).any(axis=2).mean() < 1e-3


def test_a_flat_plate_over_the_floor_still_casts():
    """A flat caster with a receiver beyond it from the light is drawn: a square plate
    over the floor shadows the floor under it, and a floor over a ball shadows the
    ball."""
    light = directional((0.0, -1.0, 0.0), shadows=True)
    state = scene(light)
    plate = obj(plane(half=0.5), material("phong", diffuse=1.0), world=translate((1.5, 0.6, 0.0)),
                name="plate")
    with_plate = dataclasses.replace(state, objects=state.objects + (plate,))
    img = levels(render(with_plate))
    plain = levels(render(dataclasses.replace(
        with_plate, lights=(dataclasses.replace(light, shadows=False),))))
    points = floor_points(CAM, SIZE)
    under = (floor_pixels(with_plate) & (np.abs(points[..., 0] - 1.5) < 0.4)
             & (np.abs(points[..., 2]) < 0.4))
    assert under.sum() > 200
    assert (img[under] < plain[under] - 20).all()

    from animator.render import shadows

    ball = obj(trimesh.creation.icosphere(2, 0.3), material("phong"), world=translate((0, -1, 0)))
    floor = state.objects[0]
    bounds = np.array([[[-3.0, 0.0, -3.0], [3.0, 0.0, 3.0]], [[-0.3, -1.3, -0.3], [0.3, -0.7, 0.3]]])
    planes = [shadows._world_plane(floor), shadows._world_plane(ball)]
    assert planes[1] is None and np.allclose(planes[0][0], [0, 1, 0]) and planes[0][1] == 0.0
    assert shadows._can_shadow(light, planes, [0, 1], [0, 1], bounds).tolist() == [True, True]
    under_light = point_light((0.0, -3.0, 0.0), shadows=True)  # below both: the floor is beyond the ball
    assert shadows._can_shadow(under_light, planes, [0, 1], [0, 1], bounds).tolist() == [False, True]


def test_a_frame_like_the_last_keeps_its_maps_and_any_change_draws_them_again(monkeypatch):
    """Drawn again with the same lights, objects and camera, a frame takes the last
    frame's shadow tables and maps (none drawn); a change to anything they are made of
    gives the picture a fresh workspace draws (the maps drawn again where it matters)."""
    from animator.render import shadows
    from animator.render.frame import draw
    from animator.render.pipeline import Workspace

    drawn = []
    real = shadows.draw_map
    monkeypatch.setattr(shadows, "draw_map", lambda *a: (drawn.append(1), real(*a))[1])
    light = spot_light((0.6, 3.0, 0.4), (-0.2, -1.0, -0.1), inner=20, outer=50, shadows=True)
    base = scene(light, softness=1.0, map_size=512)
    floor, ball = base.objects
    ws = Workspace()
    first = draw(base, ws).image.copy()
    assert drawn == [1]
    again = draw(base, ws).image
    assert drawn == [1]  # kept: no map drawn
    np.testing.assert_array_equal(again, first)
    moved = translate(CENTER + np.array([0.4, 0.0, 0.0]))
    changes = {
        "the light moved": dict(lights=(dataclasses.replace(
            light, position=np.array([0.2, 3.0, 0.4])),)),
        "its cone widened": dict(lights=(dataclasses.replace(light, outer_angle=60.0),)),
        "the ball moved": dict(objects=(floor, dataclasses.replace(ball, world=moved))),
        "the ball has other vertices": dict(objects=(floor, dataclasses.replace(
            ball, vertices=ball.vertices * 1.25))),
        "the floor receives none": dict(objects=(
            dataclasses.replace(floor, receive_shadows=False), ball)),
        "the ball casts none": dict(objects=(floor, dataclasses.replace(
            ball, cast_shadows=False))),
        "the camera moved": dict(camera=camera(**dict(CAM, position=(0.5, 4.5, 5.0)))),
        "softer": dict(shadow_softness=2.0),
        "a larger map": dict(shadow_map_size=1024),
    }
    for what, change in changes.items():
        state = dataclasses.replace(base, **change)
        got = draw(state, ws).image
        want = draw(state, Workspace()).image
        assert (got == want).all(), what
        assert (got != first).any(), what  # (a change the picture shows)
        draw(base, ws)  # back to the first frame: the maps drawn again, as they were
        np.testing.assert_array_equal(draw(base, ws).image, first)
    # the same arrays, the ball now deformed (a morph's frame): its tables are made
    # again (it may shadow itself), not the last frame's taken
    made = []
    prepare = shadows._prepare
    monkeypatch.setattr(shadows, "_prepare", lambda *a: (made.append(1), prepare(*a))[1])
    draw(base, ws)
    assert made == []  # (like the last frame: kept)
    draw(dataclasses.replace(base, objects=(floor, dataclasses.replace(ball, deformed=True))),
         ws)
    assert made == [1]


@pytest.mark.parametrize("kind", list(LIGHTS))
@pytest.mark.parametrize("softness", [0.0, 1.0])
def test_a_deformed_ball_shadows_and_is_lit_as_the_same_ball_at_rest(kind, softness):
    # a morphed object is taken as a caster that may shadow itself (nothing worked out
    # per vertex array for it, shadows._self_safe): its own lit side still finds no
    # shadow of itself (no acne), and the floor the same shadow. Where the ball's own
    # map texels are tested, a hard shadow's terminator may round another way: a few
    # pixels there (2 to 11 of 76,800 at softness 0, none at 1), by a few levels; acne
    # would darken hundreds
    state = scene(LIGHTS[kind](shadows=True), softness=softness)
    ball = state.objects[1]
    moved = dataclasses.replace(ball, vertices=ball.vertices.copy(), deformed=True)
    rest = render(state)
    deformed = render(dataclasses.replace(state, objects=(state.objects[0], moved)))
    diff = np.abs(deformed.astype(int) - rest.astype(int)).max(axis=2)
    assert diff.max() <= 4
    assert (diff > 1).sum() <= (24 if softness == 0.0 else 0)
