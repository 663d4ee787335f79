"""The `animator` command: argument parsing and exit codes, no logic of its own.

Subcommands: render, still, validate (the spine); sheet, curves (pictures for
people); preview (a live page to scrub, play and inspect); info, explain, bake (looking
inside without rendering); schema (the JSON Schema of the format). render, still and
sheet take --watch.

Exit codes: 0 done; 2 the storyboard (or the command line) is wrong; 3 the
environment failed (ffmpeg, the disk, another render holding the output); 130
interrupted (Ctrl-C, or SIGTERM, handled the same way); 1 a bug in animator.
Warnings go to stderr as `FILE:LINE:COL: warning: ...` and never change the code.
"""
from __future__ import annotations

import argparse
import atexit
import os
import re
import signal
import sys
import threading
import traceback
import warnings
from fractions import Fraction
from pathlib import Path

from animator.errors import AnimatorError, ExternalFailure, StoryboardError, UsageError, one_line

def parse_time(text: str, fps: Fraction) -> Fraction:
    """`1.5s`, `500ms`, `45f` (frames at fps) or a bare number of seconds, exactly (the
    storyboard's time grammar, animator.storyboard.units.time_from_text)."""
    from animator.storyboard.units import time_from_text

    try:
        value = time_from_text(text, fps)
    except ValueError:
        value = None
    if value is None or value < 0:
        raise UsageError(f"--at takes a time like 1.5s, 500ms or 45f, got '{text}'")
    return value


LOCATED = re.compile(r"^(?P<where>.+?:\d+:\d+): (?P<what>.*)$", re.DOTALL)


def warning_line(message: object) -> str:
    """`FILE:LINE:COL: warning: ...` for a located message, else `warning: ...`."""
    text = one_line(str(message))
    located = LOCATED.match(text)
    if located:
        return f"{located.group('where')}: warning: {located.group('what')}"
    return f"warning: {text}"


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(warning_line(message), file=sys.stderr)


def _compiling_notice():
    """On a terminal, one line on stderr when numba starts compiling the renderer's
    kernels (the first run, or after animator changed): what the wait is. Numba's
    compile event fires only for a real compilation, never for a cached kernel.
    Returns the listener installed (None off a terminal)."""
    if _said_compiling or not _is_terminal(sys.stderr):
        return None
    from numba.core import event

    from animator.progress import COMPILING

    class Notice(event.Listener):
        def on_start(self, ev) -> None:
            global _said_compiling
            if not _said_compiling and _is_terminal(sys.stderr):
                _said_compiling = True
                # on a line of its own, over a progress bar if one is drawn
                sys.stderr.write(f"\r\x1b[Kanimator: {COMPILING}\n")
                sys.stderr.flush()

        def on_end(self, ev) -> None:
            pass

    listener = Notice()
    event.register("numba:compile", listener)
    return listener


_said_compiling = False


def _early_helper() -> None:
    """On the first run after installing, the helper that compiles the strip pass
    (render/prewarm.py) starts now, while the storyboard loads, not at the first frame."""
    from animator.render import prewarm

    prewarm.early()


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, OSError, ValueError):
        return False


def _check_target(sb, out) -> None:
    """`-o` (or a default output) that must not be written: a URL, the storyboard, a
    device... (api.target_problem)."""
    from animator.api import target_problem

    problem = target_problem(sb, out)
    if problem:
        raise UsageError(problem)


def _authoring_warnings(sb) -> None:
    """The authoring checks (animator.checks), printed as warnings."""
    from animator.api import timeline
    from animator.checks import check

    for finding in check(sb, timeline(sb)):
        print(finding, file=sys.stderr)


def _time_within(text: str, sb) -> Fraction:
    t = parse_time(text, sb.output.fps)
    if t > sb.output.duration:
        raise UsageError(f"--at {text} is after the storyboard's end at "
                         f"{float(sb.output.duration):g} s")
    return t


def _watching(args: argparse.Namespace, once) -> int:
    """Run `once() -> (line to print, files read)` now, or on every change with --watch."""
    if not getattr(args, "watch", False):
        line, _ = once()
        if not args.quiet and line:
            print(line)
        return 0
    from animator.watch import watch

    watch(args.storyboard, once)
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from animator.api import check_output, check_scene, load, timeline

    sb = load(args.storyboard)
    check_output(sb)  # what `render` would refuse (an odd size for MP4, say)
    check_scene(sb)
    tl = timeline(sb)
    _authoring_warnings(sb)
    from animator.inspect import counted

    faces = sum(len(o.mesh.faces) for o in sb.objects.values())
    print(f"{args.storyboard}: ok: {float(sb.output.duration):g} s, "
          f"{counted(tl.frame_count, 'frame')} at {sb.output.fps} fps, "
          f"{sb.output.size[0]}x{sb.output.size[1]}, {counted(len(sb.objects), 'object')} "
          f"({counted(faces, 'face')}), {counted(len(tl.tracks), 'track')}")
    return 0


def _cmd_still(args: argparse.Namespace) -> int:
    from animator.api import check_scene, load, render_frame
    from animator.output.files import write_png
    from animator.watch import storyboard_files

    _compiling_notice()
    _early_helper()

    def once() -> tuple[str, list]:
        sb = load(args.storyboard)
        t = _time_within(args.at, sb)
        out = Path(args.output) if args.output else Path("renders") / f"{sb.name}-{float(t):g}s.png"
        if out.suffix.lower() != ".png":
            raise UsageError(f"a still is written as PNG; '{out}' does not end in .png")
        _check_target(sb, out)
        check_scene(sb)
        write_png(render_frame(sb, t), out)
        return str(out), storyboard_files(sb)

    return _watching(args, once)


def _cmd_render(args: argparse.Namespace) -> int:
    from animator.api import check_scene, load, render_video, timeline
    from animator.frames import parse_frame_range
    from animator.watch import storyboard_files

    _compiling_notice()
    if not args.scheduler and (args.workers or 1) <= 1:  # drawn in this process
        _early_helper()

    def once() -> tuple[str, list]:
        sb = load(args.storyboard)
        frame_range = None
        if args.frames:
            try:
                frame_range = parse_frame_range(args.frames, timeline(sb).frame_count)
            except ValueError as e:
                raise UsageError(str(e)) from None
        check_scene(sb)  # before the warnings about a scene that cannot be drawn
        _authoring_warnings(sb)
        out = render_video(sb, args.output, frame_range=frame_range,
                           progress=False if args.quiet or args.watch else None,
                           workers=args.workers, scheduler=args.scheduler, fresh=args.fresh,
                           manifest=args.manifest, chunk_frames=args.chunk_frames)
        return str(out), storyboard_files(sb)

    return _watching(args, once)


def _cmd_sheet(args: argparse.Namespace) -> int:
    from animator.api import check_scene, load
    from animator.sheet import MAX_BETWEEN, MAX_WIDTH, MIN_WIDTH, default_sheet_path, write_sheet
    from animator.watch import storyboard_files

    if not 0 <= args.between <= MAX_BETWEEN:
        raise UsageError(f"--between takes 0 to {MAX_BETWEEN} in-betweens per gap, "
                         f"got {args.between}")
    if not MIN_WIDTH <= args.width <= MAX_WIDTH:
        raise UsageError(f"--width takes {MIN_WIDTH} to {MAX_WIDTH} pixels, got {args.width}")
    if args.output and Path(args.output).suffix.lower() != ".png":
        raise UsageError(f"a sheet is written as PNG; '{args.output}' does not end in .png")

    _compiling_notice()
    _early_helper()

    def once() -> tuple[str, list]:
        sb = load(args.storyboard)
        out = Path(args.output) if args.output else default_sheet_path(sb)
        _check_target(sb, out)
        check_scene(sb)
        sheet = write_sheet(sb, out, between=args.between, width=args.width)
        panels = len(sheet.panels)
        return (f"{out} ({panels} panel{'s' if panels != 1 else ''} of "
                f"{sheet.panel_size[0]}x{sheet.panel_size[1]})", storyboard_files(sb))

    return _watching(args, once)


def _cmd_curves(args: argparse.Namespace) -> int:
    from animator.api import load, timeline
    from animator.inspect import fps_text, select, seconds
    from animator.plot import default_curves_path, write_curves

    sb = load(args.storyboard)
    tl = timeline(sb)
    names = select(tl, args.track)
    out = Path(args.output) if args.output else default_curves_path(sb.name)
    if out.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise UsageError(f"curves are written as .png, .svg or .pdf; '{out}' is not")
    _check_target(sb, out)
    subtitle = (f"{sb.path} · {seconds(sb.output.duration)}, {tl.frame_count} frames at "
                f"{fps_text(sb.output.fps)} fps\n"
                "dots and ticks: the frames · diamonds and dashed lines: the keys · "
                "orange: overshoot past the keys · red dotted: a jump")
    write_curves(tl, out, names, title=sb.title or sb.name, subtitle=subtitle)
    if not args.quiet:
        print(f"{out} ({len(names)} propert{'ies' if len(names) != 1 else 'y'})")
    return 0


def _cmd_preview(args: argparse.Namespace) -> int:
    from animator.preview.server import serve

    if args.port is not None and not 0 <= args.port <= 65535:
        raise UsageError(f"--port takes 0 (any free port) to 65535, got {args.port}")
    return serve(args.storyboard, host=args.host, port=args.port,
                 open_browser=not args.no_browser)


def _cmd_info(args: argparse.Namespace) -> int:
    import json

    from animator.api import load, timeline
    from animator.inspect import format_info, info_data

    sb = load(args.storyboard)
    data = info_data(sb, timeline(sb))
    print(json.dumps(data, indent=2) if args.json else format_info(data))
    return 0


def _cmd_explain(args: argparse.Namespace) -> int:
    from animator.api import load, timeline
    from animator.inspect import (
        check_property, explain_data, explain_light_data, format_explain, format_explain_light,
    )

    sb = load(args.storyboard)
    tl = timeline(sb)
    t = _time_within(args.at, sb)
    if args.property in sb.lights:  # a light: its values, its cone, its shadow maps
        print(format_explain_light(explain_light_data(sb, tl, args.property, t)))
        return 0
    names = [args.property] if args.property else list(tl.tracks)
    for name in names:
        check_property(tl, name)
    if not names:
        print(f"{sb.path}: nothing is animated; name a property to see its value")
    print("\n\n".join(format_explain(explain_data(sb, tl, name, t)) for name in names))
    return 0


def _cmd_bake(args: argparse.Namespace) -> int:
    from animator.api import load, timeline
    from animator.frames import parse_frame_range
    from animator.inspect import bake, bake_csv, counted, select, write_bake

    sb = load(args.storyboard)
    tl = timeline(sb)
    names = select(tl, args.track)
    frames = None
    if args.frames:
        try:
            frames = parse_frame_range(args.frames, tl.frame_count)
        except ValueError as e:
            raise UsageError(str(e)) from None
    if args.output and args.output != "-" and \
            Path(args.output).suffix.lower() not in (".csv", ".npz"):
        raise UsageError(f"bake writes .csv or .npz (or - for CSV on stdout); "
                         f"'{args.output}' is neither")
    baked = bake(tl, names, frames)
    if args.output and args.output != "-":
        _check_target(sb, Path(args.output))
    if not args.output or args.output == "-":
        sys.stdout.write(bake_csv(baked, tl))
        return 0
    out = write_bake(baked, tl, args.output)
    if not args.quiet:
        print(f"{out} ({counted(len(baked['frame']), 'frame')}, "
              f"{counted(len(names), 'property', 'properties')})")
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    from animator.schema import schema_text, write_schema

    if args.output:
        write_schema(args.output)
    else:
        sys.stdout.write(schema_text())
    return 0


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive whole number, not {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    from animator.frames import CHUNK_FRAMES

    parser = argparse.ArgumentParser(
        prog="animator", description="Render keyframe storyboards (YAML) to shaded video.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("render", help="render a storyboard to MP4, WebM, MOV, GIF or PNG "
                                      "frames",
                       description="Render a storyboard. The output's suffix picks the "
                                   "format: .mp4 (H.264), .webm (VP9), .mov (ProRes 4444), "
                                   ".gif (one optimised palette, looping), or no suffix for "
                                   "a folder of PNG frames named by frame number (0000.png, "
                                   "...). A transparent background keeps its alpha in all "
                                   "but MP4; output.audio goes into MP4 and WebM.")
    p.add_argument("storyboard")
    p.add_argument("-o", "--output", help="output file or folder (default: output.file or "
                                          "renders/NAME.mp4)")
    p.add_argument("--frames", metavar="A:B", help="render frames A up to, not including, B")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no output path")
    p.add_argument("--watch", action="store_true",
                   help="render again whenever the storyboard changes (Ctrl-C to stop)")
    p.add_argument("--workers", type=_positive, metavar="N",
                   help="local worker processes for MP4 (default 1: this process, its kernels "
                        "on every core, one encoder for all chunks)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="render the MP4's chunks on a Dask distributed cluster, e.g. "
                        "tcp://10.0.0.5:8786 (needs the 'cluster' extra)")
    p.add_argument("--fresh", action="store_true",
                   help="ignore the segments an interrupted render left; start over")
    p.add_argument("--manifest", action="store_true",
                   help="also write OUTPUT.frames.sha256: the SHA-256 of every raw frame")
    p.add_argument("--chunk-frames", type=_positive, metavar="N",
                   help=f"frames per MP4 segment (default {CHUNK_FRAMES})")
    p.set_defaults(run=_cmd_render)

    p = sub.add_parser("still", help="render one frame to PNG (RGBA when transparent)",
                       description="Render the frame at one time to a PNG: the picture a "
                                   "video of the storyboard shows then (motion blur "
                                   "included), RGBA over a transparent background.")
    p.add_argument("storyboard")
    p.add_argument("--at", default="0s", help="time: 1.5s, 500ms, 45f (default 0s)")
    p.add_argument("-o", "--output", help="PNG file (default: renders/NAME-Ts.png)")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print the output path")
    p.add_argument("--watch", action="store_true",
                   help="render again whenever the storyboard changes (Ctrl-C to stop)")
    p.set_defaults(run=_cmd_still)

    p = sub.add_parser("validate", help="check a storyboard without rendering",
                       description="Read and check a storyboard as render would, without "
                                   "drawing a frame: every error with its file, line and "
                                   "key (exit code 2), the warnings, then a one-line "
                                   "summary.")
    p.add_argument("storyboard")
    p.set_defaults(run=_cmd_validate)

    p = sub.add_parser("sheet", help="the storyboard sheet: a panel per key frame, captioned",
                       description="Draw the storyboard as a contact sheet: one panel per "
                                   "key frame, rendered at its time, with its label, time "
                                   "and what it keys; the title on top.")
    p.add_argument("storyboard")
    p.add_argument("-o", "--output", help="PNG file (default: renders/NAME-sheet.png)")
    p.add_argument("--between", type=int, default=0, metavar="N",
                   help="add N faded in-betweens per gap between key frames")
    p.add_argument("--width", type=int, default=1280, metavar="PX",
                   help="the sheet's width in pixels (default 1280)")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print the output path")
    p.add_argument("--watch", action="store_true",
                   help="draw again whenever the storyboard changes (Ctrl-C to stop)")
    p.set_defaults(run=_cmd_sheet)

    p = sub.add_parser("curves", help="the curve atlas: every animated property over time",
                       description="Plot every animated property over time: its value and "
                                   "its speed, the keys, the frame times, jumps and "
                                   "overshoot. Needs matplotlib (pip install "
                                   "matplotlib; in a clone, pip install '.[plot]').")
    p.add_argument("storyboard")
    p.add_argument("-o", "--output", help="PNG (or .svg, .pdf) file (default: "
                                          "renders/NAME-curves.png)")
    p.add_argument("--track", action="append", metavar="NAME",
                   help="only this property (repeatable; patterns like 'ball.*' work)")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print the output path")
    p.set_defaults(run=_cmd_curves)

    p = sub.add_parser("preview", help="a live page to scrub, play and inspect a storyboard",
                       description="Serve a page on this machine that shows the storyboard "
                                   "frame by frame as you scrub or play it, with its key "
                                   "frames, its curves and explain under the pointer; it "
                                   "reloads on every save. Runs until Ctrl-C. The page and "
                                   "its API: docs/preview.md.")
    p.add_argument("storyboard")
    p.add_argument("--port", type=int, metavar="N",
                   help="the port (default 8750, or a free one when that is taken; "
                        "0: any free port)")
    p.add_argument("--host", default="127.0.0.1",
                   help="the address to listen on (default 127.0.0.1: this machine only; "
                        "any other is reachable from elsewhere, and a warning says so)")
    p.add_argument("--no-browser", action="store_true",
                   help="do not open the page in the default browser")
    p.set_defaults(run=_cmd_preview)

    p = sub.add_parser("info", help="duration, frames, objects, tracks, eases and curves",
                       description="What a storyboard holds: its duration and frames, "
                                   "size, objects (with their meshes and materials), "
                                   "lights, cameras and tracks with their eases and "
                                   "curves.")
    p.add_argument("storyboard")
    p.add_argument("--json", action="store_true", help="as JSON")
    p.set_defaults(run=_cmd_info)

    p = sub.add_parser("explain", help="why a property has its value at a time",
                       description="Which two keys a time falls between (with the lines "
                                   "they are written on), the local and eased progress, "
                                   "the ease, the curve and the value.")
    p.add_argument("storyboard")
    p.add_argument("property", nargs="?",
                   help="e.g. ball.position (default: every animated property), or a "
                        "light's name: its cone and shadow settings")
    p.add_argument("--at", required=True, help="time: 1.25s, 500ms, 45f")
    p.set_defaults(run=_cmd_explain)

    p = sub.add_parser("bake", help="every animated property at every frame, as CSV or NPZ",
                       description="Every animated property's value at every frame (a "
                                   "column per channel), as the renderer sees it: CSV on "
                                   "stdout or to a file, or NPZ arrays, for tests and "
                                   "other tools.")
    p.add_argument("storyboard")
    p.add_argument("-o", "--output", help=".csv or .npz file (default: CSV on stdout)")
    p.add_argument("--track", action="append", metavar="NAME",
                   help="only this property (repeatable; patterns like 'ball.*' work)")
    p.add_argument("--frames", metavar="A:B", help="frames A up to, not including, B")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="do not print the output path (with -o)")
    p.set_defaults(run=_cmd_bake)

    p = sub.add_parser("schema", help="print the JSON Schema of the storyboard format",
                       description="Print the JSON Schema of the storyboard format (the one "
                                   "in docs/storyboard.schema.json), for an editor's "
                                   "completion and checks.")
    p.add_argument("-o", "--output", help="write it to this file instead")
    p.set_defaults(run=_cmd_schema)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is, as Ctrl-C's KeyboardInterrupt is: the same
    clean-up runs (encoders and workers stopped, temporary files removed)."""


def _terminate(signum, frame) -> None:
    raise Terminated()


def run() -> None:
    """The `animator` command (and `python -m animator`): main(), then leave at once.

    Python's own exit tears the interpreter down object by object after the exit
    handlers, and with numba's compiled kernels loaded that took 0.24 s after a warm
    `animator still` of the sphere (a quarter of its time) and 0.7 s after a first one
    that compiled them. Everything the command wrote is closed by then; so once the exit
    handlers have run (temporary folders, helper processes, logging) and stdout and
    stderr are flushed, the process ends with main()'s exit code (os._exit). Where a
    Python thread that is not a daemon is still running, Python's exit runs as usual
    (it waits for it)."""
    code = main()
    if any(not t.daemon for t in threading.enumerate() if t is not threading.main_thread()):
        sys.exit(code)
    try:
        atexit._run_exitfuncs()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):  # the reader has gone; a closed stream
                pass
    os._exit(code)


def _negative_times_joined(argv: list[str]) -> list[str]:
    """'--at -1s' as '--at=-1s': argparse reads a value that starts with '-' and is not
    a plain number as an option, and would answer '--at: expected one argument' instead
    of saying what is wrong with the time."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] == "--at" and i + 1 < len(argv) and re.match(r"-[0-9.]", argv[i + 1]):
            out.append(f"--at={argv[i + 1]}")
            i += 2
            continue
        out.append(argv[i])
        i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(_negative_times_joined(argv))
    warnings.showwarning = _show_warning
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        code = args.run(args)
        sys.stdout.flush()  # here, where a reader that has gone is caught, not at exit
        return code
    except AnimatorError as e:
        print(f"animator: {one_line(str(e))}" if not isinstance(e, StoryboardError) else str(e),
              file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt as e:
        how = "stopped (SIGTERM)" if isinstance(e, Terminated) else "interrupted"
        resume = ("; a render to MP4 keeps the chunks it finished, and the same command "
                  "resumes from them (--fresh starts over)"
                  if getattr(args, "run", None) is _cmd_render else "")
        print(f"animator: {how}; earlier output left as it was{resume}", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader stopped reading (`animator bake ... | head`)
        # Python's advice (the signal module's docs, "Note on SIGPIPE"): point stdout at
        # devnull, so the flush at exit finds somewhere to put what is left in its buffer
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except OSError as e:  # disk full, permissions: the environment, not the storyboard
        print(f"animator: {ExternalFailure(str(e))}", file=sys.stderr)
        return ExternalFailure.exit_code
    except Exception:  # a bug in animator: say so, with the traceback to report
        traceback.print_exc()
        print("animator: internal error (a bug in animator; please report it with the "
              "traceback above)", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
