"""Motion blur (render.motion_blur): the sub-frame times, the mean in linear light, the
same frames everywhere (chunks, workers, manifests, still, sheet), samples 1 as no blur."""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

import animator
from animator import blur
from animator.errors import StoryboardError, StoryboardWarning
from animator.render import encode_linear, render_linear
from animator.render.encode import srgb_decode
from animator.storyboard.loader import loads

from builders import small_board

F = Fraction


def test_sub_frame_times_are_the_contracts():
    times = blur.sample_times(F(1), 4, F(1, 2), F(10), F(2), False)
    # t + ((k + 1/2) / 4 - 1/2) * 0.5 / 10
    assert times == [F(1) + (F(2 * k + 1, 8) - F(1, 2)) / 20 for k in range(4)]
    assert times == [F(1) - F(3, 160), F(1) - F(1, 160), F(1) + F(1, 160), F(1) + F(3, 160)]
    assert blur.sample_times(F(1), 1, F(1, 2), F(10), F(2), False) == [F(1)]


def test_sub_frame_times_are_clamped_or_wrapped():
    at_start = blur.sample_times(F(0), 2, F(1), F(10), F(2), False)
    assert at_start == [F(0), F(1, 40)]
    at_end = blur.sample_times(F(2), 2, F(1), F(10), F(2), False)
    assert at_end == [F(2) - F(1, 40), F(2)]
    looped = blur.sample_times(F(0), 2, F(1), F(10), F(2), True)
    assert looped == [F(2) - F(1, 40), F(1, 40)]


def test_motion_blur_is_read_and_checked():
    sb = loads(small_board(render={"motion_blur": {"samples": 8, "shutter": 0.25}}), "t.yaml")
    assert sb.render.motion_blur.samples == 8 and sb.render.motion_blur.shutter == F(1, 4)
    tl = animator.timeline(sb)
    assert tl.scene.blur_samples == 8 and tl.scene.blur_shutter == F(1, 4)
    for value, fragment in (({"samples": 0}, "samples (renders per frame) must be"),
                            ({"samples": 65}, "at most 64"),
                            ({"samples": 2.5}, "whole number"),
                            ({"shutter": -1}, "shutter (in frame intervals) must be"),
                            ({"shuter": 1}, "did you mean 'shutter'?"),
                            ("fast", "must be a mapping")):
        with pytest.raises(StoryboardError) as info:
            loads(small_board(render={"motion_blur": value}), "t.yaml")
        assert info.value.location.line == 3 and fragment in str(info.value), str(info.value)
    with pytest.warns(StoryboardWarning, match="longer than a frame interval"):
        loads(small_board(render={"motion_blur": {"samples": 2, "shutter": 1.5}}), "t.yaml")
    with pytest.warns(StoryboardWarning, match="samples 1, so there is no blur"):
        loads(small_board(render={"motion_blur": {"shutter": 0.5}}), "t.yaml")


# a white bar 2 units (40 px) wide, seen from the front by an orthographic camera
# (20 px per unit), moving right at 10 units/s: at 10 fps that is 20 px per frame
BAR = dict(
    output={"size": [160, 40], "fps": 10, "duration": "0.4s"},
    render={"encoding": "linear", "ambient": 1, "shading": "flat", "antialias": 4},
    camera={"position": [0, 0, 5], "projection": "orthographic", "height": 2},
    objects={"ball": None, "bar": {"mesh": {"box": {"size": [2, 1, 0.2]}},
                     "material": {"color": "white", "diffuse": 1, "specular": 0}}},
    keyframes=[{"at": "0s", "bar": {"position": [-2, 0, 0]}},
               {"at": "0.4s", "bar": {"position": [2, 0, 0]}}],
)


def bar_row(**render) -> np.ndarray:
    sb = loads(small_board(**{**BAR, "render": {**BAR["render"], **render}}), "bar.yaml")
    return animator.render_frame(sb, F(2, 10))[20, :, 0].astype(np.float64) / 255.0


def test_a_moving_bar_keeps_its_energy_and_widens_by_speed_times_shutter():
    sharp = bar_row()
    blurred = bar_row(motion_blur={"samples": 16, "shutter": 0.5})
    assert np.isclose(sharp.sum(), 40, atol=0.5)
    assert abs(blurred.sum() - sharp.sum()) < 0.01 * sharp.sum()
    # 10 units/s x 0.5 / 10 fps = 0.5 units = 10 px wider (the 16 samples span 15/16
    # of it), and ramps instead of edges
    widening = np.count_nonzero(blurred > 0) - np.count_nonzero(sharp > 0)
    assert abs(widening - 10 * 15 / 16) <= 1.5, widening
    assert np.count_nonzero((blurred > 0.02) & (blurred < 0.98)) >= 16
    assert np.count_nonzero((sharp > 0.02) & (sharp < 0.98)) <= 2


def mean_of(frames, encoding="srgb", tone="radiometric", dither=False) -> np.ndarray:
    return blur.mean_of(frames, encoding, tone, dither)


def test_the_mean_is_taken_in_linear_light():
    """Half the sub-frames white, half black: sRGB level of linear 1/2 (188), not 128."""
    frames = [np.ones((1, 1, 3)), np.zeros((1, 1, 3))]
    assert mean_of(frames)[0, 0, 0] == 188
    assert mean_of(frames, "linear")[0, 0, 0] == 128
    assert mean_of(frames, "linear", "printer")[0, 0, 0] == 127  # 255 - round(127.5)
    # n copies of a frame encode as the frame itself, however many are averaged
    rng = np.random.default_rng(1)
    values = np.concatenate([np.linspace(-0.1, 1.1, 2400), rng.random(4800)]).reshape(8, 900, 1)
    values = values.repeat(3, axis=2)
    for encoding in ("srgb", "linear"):
        for tone in ("radiometric", "printer"):
            for dither in (False, True):
                one = encode_linear(values, encoding, tone, dither)
                for n in (1, 3, 7, 64):
                    back = mean_of([values] * n, encoding, tone, dither)
                    assert np.array_equal(back, one), (encoding, tone, dither, n)
    assert np.isclose(srgb_decode(188 / 255), 0.5, atol=0.003)


def test_straight_alpha_is_averaged_as_premultiplied():
    red = np.array([[[1.0, 0, 0, 1]]])
    clear = np.zeros((1, 1, 4))  # premultiplied: no color where there is no alpha
    half_blue = np.array([[[0, 0, 0.5, 0.5]]])  # blue at half coverage
    assert mean_of([red, clear], "linear").tolist() == [[[255, 0, 0, 128]]]
    assert mean_of([clear, clear], "linear").tolist() == [[[0, 0, 0, 0]]]
    # straight color: red 1 of 1.5 alpha, blue 0.5 of 1.5; alpha 1.5 / 2
    assert mean_of([red, half_blue], "linear").tolist() == [[[170, 0, 85, 191]]]


SETTINGS = ({}, {"dither": False}, {"encoding": "linear", "tone": "printer"},
            {"antialias": 3, "shading": "flat"}, {"antialias": 1, "shading": "gouraud"})


@pytest.mark.parametrize("transparent", (False, True))
@pytest.mark.parametrize("render", SETTINGS)
def test_the_linear_frame_encodes_to_the_rendered_frame(render, transparent):
    """render_linear before encode_linear is render, byte for byte, and a blur over a
    still scene (n equal sub-frames) gives the plain frame back."""
    from animator.render import render as render_state

    output = {"background": "transparent"} if transparent else {}
    still = [{"at": "0s"}, {"at": "1s"}]
    sb = loads(small_board(render=render, output=output), "t.yaml")
    state = animator.timeline(sb).at(0.5)
    linear = render_linear(state)
    assert linear.shape == (48, 64, 4 if transparent else 3) and linear.dtype == np.float64
    assert np.array_equal(encode_linear(linear, state.encoding, state.tone, state.dither),
                          render_state(state))
    plain = animator.render_frame(loads(small_board(render=render, output=output,
                                                    keyframes=still), "t.yaml"), 0.5)
    for n in (3, 4):
        blurred = loads(small_board(render={**render, "motion_blur": {"samples": n}},
                                    output=output, keyframes=still), "t.yaml")
        assert np.array_equal(animator.render_frame(blurred, 0.5), plain), n


def test_samples_1_is_byte_identical_to_no_blur():
    plain = loads(small_board(), "t.yaml")
    one = loads(small_board(render={"motion_blur": {"samples": 1}}), "t.yaml")
    for t in (0, 0.35, 1):
        assert np.array_equal(animator.render_frame(plain, t), animator.render_frame(one, t))


def test_still_and_sheet_show_blurred_frames():
    from animator.sheet import make_sheet, panel_storyboard

    sb = loads(small_board(render={"motion_blur": {"samples": 4, "shutter": 1}}), "t.yaml")
    plain = loads(small_board(), "t.yaml")
    blurred = animator.render_frame(sb, 0.5)
    assert not np.array_equal(blurred, animator.render_frame(plain, 0.5))
    tl, plain_tl = animator.timeline(sb), animator.timeline(plain)
    subs = [render_linear(plain_tl.at(s)) for s in blur.timeline_times(tl, 0.5)]
    assert np.array_equal(blurred, mean_of(subs, dither=plain_tl.at(0.5).dither))
    sheet = make_sheet(sb)
    panel = sheet.panels[-1]
    x, y, w, h = panel.box
    small = panel_storyboard(sb, (w, h))
    assert np.array_equal(sheet.image[y:y + h, x:x + w],
                          animator.render_frame(small, panel.time))


@pytest.mark.video
def test_blurred_frames_are_the_same_on_every_worker(tmp_path, monkeypatch):
    from animator.output.farm import frame_digest, manifest_path

    monkeypatch.chdir(tmp_path)
    sb = loads(small_board(render={"motion_blur": {"samples": 3, "shutter": 0.5}}), "t.yaml")
    here = animator.render_video(sb, "here.mp4", manifest=True, chunk_frames=4, progress=False)
    two = animator.render_video(sb, "two.mp4", manifest=True, chunk_frames=4, workers=2,
                                progress=False)
    lines = manifest_path(here).read_text().splitlines()
    assert lines == manifest_path(two).read_text().splitlines()
    tl = animator.timeline(sb)
    expected = [f"{i} {frame_digest(animator.render_frame(sb, tl.frame_time(i)))}"
                for i in range(tl.frame_count)]
    assert lines == expected
    plain = loads(small_board(), "t.yaml")
    assert frame_digest(animator.render_frame(plain, F(1, 2))) != lines[5].split()[1]


# a still scene seen by two cameras, with cuts: blur has nothing to smear, so every
# blurred frame must be one camera's plain picture, never the two laid over each other
CUTS = """
output: {{size: [48, 36], fps: 10, duration: 2s{loop}}}
render: {{shading: flat, motion_blur: {{samples: 4, shutter: 1}}}}
camera: {{position: [0, 2, 6], look_at: [0, 0.5, 0]}}
cameras:
  closeup: {{position: [2, 1.5, 2], look_at: ball, fov: 35}}
objects:
  ground: {{mesh: {{plane: {{size: [6, 6]}}}}, material: {{color: "#557799"}}}}
  ball: {{mesh: {{icosphere: {{subdivisions: 2, radius: 0.6}}}}, position: [0, 0.6, 0],
         material: {{color: tomato}}}}
keyframes:
  - at: 1s
    cut_to: closeup
{more}"""


def _unblurred(text: str):
    return loads(text.replace("motion_blur: {samples: 4, shutter: 1}",
                              "motion_blur: {samples: 1}"), "cuts.yaml")


def test_a_blurred_frame_never_mixes_the_cameras_either_side_of_a_cut():
    text = CUTS.format(loop="", more="")
    sb, plain = loads(text, "cuts.yaml"), _unblurred(text)
    tl = animator.timeline(sb)
    for frame, camera in ((9, "camera"), (10, "closeup"), (11, "closeup")):
        t = tl.frame_time(frame)
        assert {tl.live_camera(s) for s in blur.timeline_times(tl, t)} == {camera}
        np.testing.assert_array_equal(animator.render_frame(sb, t),
                                      animator.render_frame(plain, t))
    # the sub-frames that would cross the cut stay on their frame's side of it: at the
    # cut's frame they wait for it, just before it they stop short of it
    assert blur.timeline_times(tl, F(1)) == [F(1), F(1), F(1) + F(1, 80), F(1) + F(3, 80)]
    before = blur.timeline_times(tl, F(98, 100))
    assert before[:3] == [F(98, 100) + d for d in (-F(3, 80), -F(1, 80), F(1, 80))]
    assert before[3] == 1 - blur.BEFORE_CUT and tl.live_camera(before[3]) == "camera"


def test_a_looping_blur_wraps_round_only_within_one_camera():
    # closeup is live from 1 s to the end, camera from 0: frame 0 must not take
    # closeup's picture from the end of the loop
    text = CUTS.format(loop=", loop: true", more="")
    sb, plain = loads(text, "cuts.yaml"), _unblurred(text)
    tl = animator.timeline(sb)
    times = blur.timeline_times(tl, F(0))
    assert {tl.live_camera(s) for s in times} == {"camera"} and min(times) == 0
    np.testing.assert_array_equal(animator.render_frame(sb, 0), animator.render_frame(plain, 0))
    # cut back to camera before the end: the seam is inside one camera's shot, so the
    # blur wraps round it as before
    back = CUTS.format(loop=", loop: true", more="  - at: 1.5s\n    cut_to: camera\n")
    tl = animator.timeline(loads(back, "cuts.yaml"))
    times = blur.timeline_times(tl, F(0))
    assert times == blur.sample_times(F(0), 4, F(1), F(10), F(2), True)
    assert max(times) > F(19, 10)
