"""Benchmark tool: where a frame's time goes, kernel by kernel, sampled by Linux perf.

    python benchmarks/profile_kernels.py [--scene dense] [--seconds 8] [--top 25]

perf sees numba's machine code as anonymous memory, without names. This draws a scene
of benchmarks/frame_scenes.py (or `ab.py`'s `textured`, `dense-floor`, `crowd-spot`,
each turning, so shadow maps are drawn every frame; `-still` after the name: not
turning, the maps kept) in a fresh Python on one thread
(NUMBA_NUM_THREADS=1), with an empty kernel cache and no prewarm helper, so that every
kernel is compiled in that process and numba's code libraries still hold their LLVM
modules; it then writes perf's symbol map for the process (/tmp/perf-PID.map: each
compiled function's address and size, from those modules), keeps drawing, and perf
samples it for `--seconds`. Printed: perf's report by symbol (the share of samples in
each kernel, numba's and Python's own functions among them). Needs `perf` (Debian's
linux-perf); the compile first takes some 20 s.

What it found first: numba's reference counting (NRT_incref / NRT_decref) at 7 % of
the sphere's frame, from scratch rows the strip pass made and passed uncounted-for
(strips.draw_strips now borrows them).
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Run in the profiled Python: the scene drawn, the map written, then drawing on.
_CHILD = r"""
import gc, os, sys, time
sys.path.insert(0, sys.argv[3])
import frame_scenes as fs
from animator.render import render

name, seconds = sys.argv[1], float(sys.argv[2])
if name in ("dense-floor", "crowd-spot", "point-floor"):
    scene = fs.shadow_scenes(True)[name]  # built once: its meshes the same every frame
    states = [fs.turned(scene, a) for a in range(0, 60, 2)]
elif name.endswith("-still"):
    states = [fs.shadow_scenes(True)[name[:-len("-still")]]]
elif name == "textured":
    states = [fs.textured_sphere_frame()]
else:
    states = [dict(fs.build_scenes())[name]]
for s in states:
    render(s)

from numba.core.dispatcher import Dispatcher
entries, seen = {}, set()

def visit(lib):
    if id(lib) in seen:
        return
    seen.add(id(lib))
    module = getattr(lib, "_final_module", None)
    for f in (module.functions if module is not None else ()):
        if not f.is_declaration:
            try:
                address = lib.get_pointer_to_function(f.name)
            except Exception:
                continue
            if address:
                entries[address] = f.name
    for sub in getattr(lib, "_linking_libraries", ()):
        visit(sub)

for obj in gc.get_objects():
    if isinstance(obj, Dispatcher):
        for cres in obj.overloads.values():
            visit(cres.library)
starts = sorted(entries)
with open(f"/tmp/perf-{os.getpid()}.map", "w") as out:
    for i, a in enumerate(starts):
        size = min(starts[i + 1] - a if i + 1 < len(starts) else 1 << 16, 1 << 20)
        out.write(f"{a:x} {size:x} {entries[a]}\n")
print("mapped", len(starts), flush=True)
end = time.monotonic() + seconds + 2.0
i = 0
while time.monotonic() < end:
    render(states[i % len(states)])
    i += 1
"""


def _short(symbol: str) -> str:
    """numba's mangled name (_ZN8animator6render6raster12raster_stripB3v45...) as
    animator.render.raster.raster_strip; any other name as it is."""
    s = symbol[len("cfunc."):] if symbol.startswith("cfunc.") else symbol
    if not s.startswith("_ZN"):
        return symbol
    i, names = 3, []
    while i < len(s) and s[i].isdigit():
        j = i
        while s[j].isdigit():
            j += 1
        k = int(s[i:j])
        names.append(s[j:j + k])
        i = j + k
    return ".".join(names) or symbol


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="dense",
                        help="sphere, sphere-640, dense, crowd (frame_scenes.py), textured, "
                             "dense-floor, crowd-spot or point-floor (turning, shadows on; "
                             "with -still: not turning, their maps kept)")
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--top", type=int, default=25)
    args = parser.parse_args()
    perf = shutil.which("perf")
    if perf is None:
        print("profile_kernels: needs Linux perf (Debian: apt-get install linux-perf)",
              file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="animator-profile-") as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "cache"),
                   ANIMATOR_PREWARM="0", NUMBA_NUM_THREADS="1",
                   PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        child = subprocess.Popen([sys.executable, "-c", _CHILD, args.scene, str(args.seconds),
                                  str(ROOT / "benchmarks")], env=env, cwd=ROOT,
                                 stdout=subprocess.PIPE, text=True)
        line = child.stdout.readline()  # after the compile: "mapped N"
        if not line.startswith("mapped"):
            child.wait()
            print("profile_kernels: the scene did not draw", file=sys.stderr)
            return 1
        data = Path(tmp) / "perf.data"
        subprocess.run([perf, "record", "-q", "-p", str(child.pid), "-o", str(data),
                        "-F", "2000", "--", "sleep", str(args.seconds)],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        child.wait()
        report = subprocess.run([perf, "report", "-i", str(data), "--no-children",
                                 "--sort", "sym", "--stdio"], capture_output=True, text=True)
        map_file = Path(f"/tmp/perf-{child.pid}.map")
        map_file.unlink(missing_ok=True)
    rows = [r for r in report.stdout.splitlines() if r.strip() and not r.startswith("#")]
    print(f"{args.scene}: one thread, {args.seconds:g} s sampled; share of samples by "
          f"function ({line.split()[1]} compiled functions named)")
    for row in rows[:args.top]:
        m = re.match(r"\s*([\d.]+%)\s+\[\.\]\s+(\S+)", row)
        if m:
            print(f"  {m.group(1):>7}  {_short(m.group(2))}")
        else:
            print("  " + row.strip()[:100])
    return 0


if __name__ == "__main__":
    sys.exit(main())
