"""Run the animator command in this process and print its peak resident memory at exit.

    python benchmarks/peak_rss.py render board.yaml -o out.mp4 -q

The last line on stderr is `peak_rss_kib N`: VmHWM of this process (the animator
process itself; ffmpeg, its child, is not counted). The command runs as the installed
`animator` runs it (animator.cli.run, the entry point: its exit handlers, then
os._exit), so a timed run ends when the command does, without the interpreter's own
teardown, which the command skips (0.7 s after a first still that compiled the
kernels, a quarter of a second after a warm one).
"""
from __future__ import annotations

import atexit
import sys


def _peak_kib() -> int:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    import resource

    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def main() -> None:
    from animator.cli import run

    # registered first, so run last of the exit handlers (after the command's own)
    atexit.register(lambda: print(f"peak_rss_kib {_peak_kib()}", file=sys.stderr))
    sys.argv = ["animator", *sys.argv[1:]]
    run()


if __name__ == "__main__":
    main()
