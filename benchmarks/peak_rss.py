"""Run the animator command in this process and print its peak resident memory at exit.

    python benchmarks/peak_rss.py render board.yaml -o out.mp4 -q

The last line on stderr is `peak_rss_kib N`: VmHWM of this process (the animator
process itself; ffmpeg, its child, is not counted).
"""
from __future__ import annotations

import sys


def _peak_kib() -> int:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    import resource

    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


def main() -> int:
    from animator.cli import main as animator_main

    try:
        return animator_main(sys.argv[1:])
    finally:
        print(f"peak_rss_kib {_peak_kib()}", file=sys.stderr)


if __name__ == "__main__":
    raise SystemExit(main())
