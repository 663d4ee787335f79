"""Groups and stagger: each member's offset for every `from` and for `each` and
`amount`, against GSAP's rule written out here and against GSAP's own numbers
(tests/data/gsap_distribute.json, from gsap.utils.distribute); random is a permutation
fixed by its seed; and a group in a storyboard keys each member at its own time."""
from __future__ import annotations

import json
from fractions import Fraction as F
from pathlib import Path

import pytest

import animator
from animator.storyboard.loader import loads
from animator.storyboard.stagger import offsets, permutation

GSAP = json.loads((Path(__file__).parent / "data" / "gsap_distribute.json").read_text())


def gsap_rule(n: int, origin: str, each=None, amount=None) -> list[F]:
    """GSAP 3's distribute() for a plain list, written out: the distance of member i
    from the origin (i + 1/2 from start, n - 1/2 - i from end, |i - (n-1)/2| from center
    and edges), shifted so the nearest is 0 and scaled so the farthest is the spread
    (amount, or each * (n - 1)); edges counts from the far end; all equal gives 0."""
    spread = amount if amount is not None else each * (n - 1)
    if origin == "start":
        d = [F(i) + F(1, 2) for i in range(n)]
    elif origin == "end":
        d = [F(n) - F(1, 2) - i for i in range(n)]
    else:
        d = [abs(F(i) - F(n - 1, 2)) for i in range(n)]
    low, high = min(d), max(d)
    share = [(x - low) / (high - low) if high > low else F(0) for x in d]
    if origin == "edges":
        return [spread * (1 - s) for s in share]
    return [spread * s for s in share]


WRITTEN = {  # the rule's values, by hand, for each = 1/10 s
    (1, "start"): [0], (1, "center"): [0], (1, "edges"): [0],
    (2, "start"): [0, F(1, 10)], (2, "end"): [F(1, 10), 0], (2, "center"): [0, 0],
    (2, "edges"): [F(1, 10), F(1, 10)],
    (5, "start"): [0, F(1, 10), F(2, 10), F(3, 10), F(4, 10)],
    (5, "end"): [F(4, 10), F(3, 10), F(2, 10), F(1, 10), 0],
    (5, "center"): [F(4, 10), F(2, 10), 0, F(2, 10), F(4, 10)],
    (5, "edges"): [0, F(2, 10), F(4, 10), F(2, 10), 0],
    (8, "start"): [F(i, 10) for i in range(8)],
    # an even count: the middle two lead, and the spread is still each * 7 = 0.7 s
    (8, "center"): [F(7, 10), F(7, 15), F(7, 30), 0, 0, F(7, 30), F(7, 15), F(7, 10)],
    (8, "edges"): [0, F(7, 30), F(7, 15), F(7, 10), F(7, 10), F(7, 15), F(7, 30), 0],
}


@pytest.mark.parametrize("n", [1, 2, 5, 8])
@pytest.mark.parametrize("origin", ["start", "end", "center", "edges"])
def test_each_follows_gsaps_rule(n, origin):
    got = offsets(n, each=F(1, 10), origin=origin)
    assert got == gsap_rule(n, origin, each=F(1, 10))
    if (n, origin) in WRITTEN:
        assert got == WRITTEN[(n, origin)]


@pytest.mark.parametrize("n", [1, 2, 5, 8])
@pytest.mark.parametrize("origin", ["start", "end", "center", "edges"])
def test_amount_spreads_the_whole_group(n, origin):
    got = offsets(n, amount=F(6, 10), origin=origin)
    assert got == gsap_rule(n, origin, amount=F(6, 10))
    if n > 2:
        assert max(got) - min(got) == F(6, 10)


@pytest.mark.parametrize("case", GSAP["cases"],
                         ids=[f"{c['n']}-{c['from']}-{'each' if 'each' in c else 'amount'}"
                              for c in GSAP["cases"]])
def test_gsap_itself_agrees(case):
    spread = {"each": F(str(case["each"]))} if "each" in case else \
        {"amount": F(str(case["amount"]))}
    got = offsets(case["n"], origin=case["from"], **spread)
    assert [float(x) for x in got] == pytest.approx(case["offsets"], abs=1e-7)


def test_random_is_a_permutation_fixed_by_its_seed():
    start = offsets(8, each=F(1, 10))
    first = offsets(8, each=F(1, 10), origin="random", seed=3)
    assert sorted(first) == start and first != start
    assert offsets(8, each=F(1, 10), origin="random", seed=3) == first
    others = {tuple(offsets(8, each=F(1, 10), origin="random", seed=s)) for s in range(20)}
    assert len(others) > 15  # seeds differ
    assert sorted(permutation(8, 5)) == list(range(8))


BOARD = """
output: {fps: 10}
objects:
  b1: {mesh: box}
  b2: {mesh: box}
  b3: {mesh: box}
  b4: {mesh: box}
  b5: {mesh: box}
groups:
  boxes: [b1, b2, b3, b4, b5]
keyframes:
  - at: 1s
    boxes: {scale: 2, ease: out-back, stagger: 0.1s}
  - at: 3s
    boxes: {position: {by: [0, 2, 0]}, stagger: {amount: 0.6s, from: center}}
"""


def test_a_group_keys_each_member_at_its_own_time():
    sb = loads(BOARD, "g.yaml")
    assert sb.groups == {"boxes": ("b1", "b2", "b3", "b4", "b5")}
    scale = [k for k in sb.keyframes[0].keys]
    assert [(k.target, k.time, k.offset, k.group, k.ease) for k in scale] == [
        (f"b{i + 1}.scale", 1 + F(i, 10), F(i, 10), "boxes", "out-back") for i in range(5)]
    tl = animator.timeline(sb)
    assert tl.keys("b3.scale") == [0, F(12, 10)]
    assert [tl.keys(f"b{i}.position")[-1] for i in range(1, 6)] == \
        [3 + F(6, 10), 3 + F(3, 10), 3, 3 + F(3, 10), 3 + F(6, 10)]
    assert list(tl.value("b5.position", 4)) == [0, 2, 0]
    assert sb.output.duration == F(36, 10)  # the last staggered key


def test_a_stagger_that_overtakes_the_next_key_is_an_error():
    with pytest.raises(animator.errors.StoryboardError) as info:
        loads(BOARD.replace("at: 3s", "at: 1.2s").replace("stagger: {amount: 0.6s, "
                                                            "from: center}", "stagger: 0s")
              .replace("position: {by: [0, 2, 0]}", "scale: 3"), "g.yaml")
    message = str(info.value)
    assert message.startswith("g.yaml:15:") and "b4.scale is keyed at 1.2 s" in message
    assert "before its previous key at 1.3 s (line 13)" in message
    assert message.endswith("shorten the stagger or move the key frame")


def test_keys_out_of_order_without_a_stagger_name_the_key_frames_to_move():
    text = """version: 1
objects:
  ball: {mesh: {icosphere: {}}}
keyframes:
  - at: 2s
    ball: {position: [1, 0, 0]}
  - at: 1s
    ball: {position: [2, 0, 0]}
"""
    with pytest.raises(animator.errors.StoryboardError) as info:
        loads(text, "o.yaml")
    message = str(info.value)
    assert message.startswith("o.yaml:8:")
    assert "before its previous key at 2 s (line 6)" in message
    assert message.endswith("move one of the two key frames")


def test_a_staggered_key_after_the_end_of_the_video_is_an_error():
    text = BOARD.replace("output: {fps: 10}", "output: {fps: 10, duration: 3.5s}")
    with pytest.raises(animator.errors.StoryboardError) as info:
        loads(text, "g.yaml")
    assert str(info.value).startswith("g.yaml:15:13: ")  # the group's position
    assert "b5.position's key lands at 3.6 s (its share of the stagger)" in str(info.value)
    assert "after the end of the video (output.duration 3.5s, line 2)" in str(info.value)
