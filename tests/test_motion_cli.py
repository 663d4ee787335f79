"""Bad input for the December 2026 additions, through the command line: every new key
misspelt gets exit code 2 and one line `FILE:LINE:COL: ...` with a "did you mean", as
do the additions' other mistakes; nothing is written and no traceback is printed."""
from __future__ import annotations

import pytest

from animator.cli import main

GOOD = """\
output: {size: [64, 48], fps: 10}
cameras:
  closeup: {position: [1, 1, 3], look_at: b1}
objects:
  b1: {mesh: box, tracks: {position: {curve: bezier, handles: auto, smoothing: none}}}
  b2: {mesh: box, tracks: {scale: {delay: 0.5s, iterations: 2, direction: alternate}}}
  aimer: {mesh: none, aim: {at: b1, axis: -z, up: y}}
  shaker: {mesh: box, tracks: {rotation: {noise: {amplitude: 2, frequency: 3, seed: 1, octaves: 2}}}}
groups:
  boxes: [b1, b2]
keyframes:
  - at: 1s
    name: drop
    cut_to: closeup
    boxes: {scale: 2, stagger: {amount: 0.2s, from: center}}
  - at: drop + 0.5s
    b1: {position: {value: [1, 0, 0], handles: vector, handle_left: [-0.1s, [0, 1, 0]], handle_right: [0.1s, [0, 0, 0]]}}
    b2: {position: {by: [0, 1, 0]}}
"""

#: (what GOOD says, the mistake, the word the error points at, the hint)
MISSPELT = [
    ("cameras:", "camras:", "camras", "did you mean 'cameras'?"),
    ("groups:", "grops:", "grops", "did you mean 'groups'?"),
    ("    name: drop", "    nmae: drop", "nmae", "did you mean 'name'?"),
    ("    cut_to: closeup", "    cutto: closeup", "cutto", "did you mean 'cut_to'?"),
    ("stagger: {amount", "stager: {amount", "stager", "did you mean 'stagger'?"),
    ("{amount: 0.2s", "{amout: 0.2s", "amout", "did you mean 'amount'?"),
    ("from: center", "form: center", "form", "did you mean 'from'?"),
    ("handles: vector", "handels: vector", "handels", "did you mean 'handles'?"),
    ("handle_left:", "handle_lef:", "handle_lef", "did you mean 'handle_left'?"),
    ("{by: [0, 1, 0]}", "{bye: [0, 1, 0]}", "bye", "did you mean 'by'?"),
    ("handles: auto,", "handels: auto,", "handels", "did you mean 'handles'?"),
    ("smoothing: none", "smothing: none", "smothing", "did you mean 'smoothing'?"),
    ("delay: 0.5s", "dealy: 0.5s", "dealy", "did you mean 'delay'?"),
    ("iterations: 2", "iteration: 2", "iteration", "did you mean 'iterations'?"),
    ("direction: alternate", "directon: alternate", "directon", "did you mean 'direction'?"),
    ("{noise:", "{nosie:", "nosie", "did you mean 'noise'?"),
    ("amplitude: 2", "amplitud: 2", "amplitud", "did you mean 'amplitude'?"),
    ("octaves: 2", "octave: 2", "octave", "did you mean 'octaves'?"),
    ("aim: {at", "aimm: {at", "aimm", "did you mean 'aim'?"),
    ("axis: -z", "axsi: -z", "axsi", "did you mean 'axis'?"),
    ("mesh: none", "mesh: nonee", "nonee", "did you mean 'none'"),
    ("curve: bezier", "curve: bezeir", "bezeir", "did you mean 'bezier'?"),
    ("handles: vector", "handles: vectr", "vectr", "did you mean 'vector'?"),
    ("from: center", "from: centre", "centre", "did you mean 'center'?"),
    ("direction: alternate", "direction: alternat", "alternat", "did you mean 'alternate'?"),
    ("cut_to: closeup", "cut_to: closup", "closup", "did you mean 'closeup'?"),
    ("at: drop + 0.5s", "at: dorp + 0.5s", "dorp + 0.5s", "did you mean 'drop'?"),
]


def where(text: str, token: str) -> tuple[int, int]:
    """(line, column) of the first `token` in `text`, counted from 1."""
    for number, line in enumerate(text.splitlines(), 1):
        if token in line:
            return number, line.index(token) + 1
    raise AssertionError(f"{token!r} not in the text")


def run(tmp_path, capsys, text: str) -> tuple[int, str]:
    path = tmp_path / "motion.yaml"
    path.write_text(text)
    code = main(["validate", str(path)])
    return code, capsys.readouterr().err


def test_the_good_storyboard_validates(tmp_path, capsys):
    code, err = run(tmp_path, capsys, GOOD)
    assert code == 0 and err == "", err


@pytest.mark.parametrize("good,bad,token,hint", MISSPELT, ids=[m[1] for m in MISSPELT])
def test_a_misspelt_new_key_is_exit_2_with_a_suggestion(tmp_path, capsys, good, bad, token,
                                                        hint):
    assert good in GOOD
    text = GOOD.replace(good, bad, 1)
    line, col = where(text, token)
    code, err = run(tmp_path, capsys, text)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"{tmp_path / 'motion.yaml'}:{line}:{col}: "), lines[0]
    assert hint in lines[0]


#: (what GOOD says, the mistake, the word the error points at, a fragment of it)
OTHER = [
    ("stagger: {amount: 0.2s, from: center}", "stagger: {each: 0.1s, amount: 0.2s}",
     "amount: 0.2s}", "has both each and amount"),
    ("    b2: {position: {by: [0, 1, 0]}}", "    b2: {position: {by: [0, 1, 0]}, stagger: 1s}",
     "stagger: 1s", "stagger spreads the keys of a group's members"),
    ("handle_left: [-0.1s", "handle_left: [0.1s", "0.1s, [0, 1, 0]", "must be 0 or less"),
    ("b2: {position: {by", "b2: {visible: {by", "by: [0, 1, 0]}}", "by adds to the previous"),
    ("  boxes: [b1, b2]", "  boxes: [b1, b2, b1]", "b1]", "lists 'b1' twice"),
    ("  boxes: [b1, b2]", "  boxes: [b1, closeup]", "closeup]", "which is a camera"),
    ("  - at: drop + 0.5s", "  - at: drop - 0.5s", "drop - 0.5s", "comes before the previous"),
    ("aim: {at: b1, axis: -z, up: y}", "aim: {at: aimer}", "aimer}", "cannot aim at itself"),
    ("{curve: bezier, handles: auto, smoothing: none}", "{curve: smooth}", "vector,",
     "handles shape a curve: bezier track"),
    ("{rotation: {noise", "{visible: {noise", "{amplitude: 2", "noise moves numbers"),
    ("iterations: 2, direction", "loop: cycle, iterations: 2, direction", "iterations: 2",
     "has both loop"),
]


@pytest.mark.parametrize("good,bad,token,fragment", OTHER, ids=[o[1][:30] for o in OTHER])
def test_other_mistakes_exit_2_at_their_place(tmp_path, capsys, good, bad, token, fragment):
    assert good in GOOD
    text = GOOD.replace(good, bad, 1)
    line, col = where(text, token)
    code, err = run(tmp_path, capsys, text)
    assert code == 2, err
    assert err.startswith(f"{tmp_path / 'motion.yaml'}:{line}:{col}: "), err
    assert fragment in err and "Traceback" not in err
