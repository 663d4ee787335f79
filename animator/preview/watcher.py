"""Watch the storyboard and the files it reads; reload the project after a save.

The files are polled as `--watch` polls them (animator.watch.signature: modification
time, size and inode), and a change is acted on once the files have stayed the same for
one poll, so an editor's save in several writes is read once, whole. After each reload
every page is told: a `reload` event when the storyboard loaded, an `error` event (with
FILE:LINE:COL and the message) when it did not. One line per reload goes to the
terminal too.
"""
from __future__ import annotations

import sys
import threading
import time
import warnings
from typing import TextIO

from animator.errors import StoryboardWarning
from animator.preview.events import EventHub
from animator.preview.project import Project
from animator.watch import INTERVAL, signature


class Watcher(threading.Thread):
    """A thread that reloads `project` after each save and publishes what happened."""

    def __init__(self, project: Project, hub: EventHub, *, interval: float = INTERVAL,
                 out: TextIO | None = None):
        super().__init__(name="animator-preview-watcher", daemon=True)
        self.project, self.hub, self.interval = project, hub, interval
        self.out = sys.stderr if out is None else out
        self._stop_event = threading.Event()
        # the files as they were at the last load: taken now (made just after the load),
        # so a save before the thread starts is still a change
        self._files = project.files()
        self._done = signature(self._files)

    def stop(self) -> None:
        self._stop_event.set()

    def run(self) -> None:
        files, done = self._files, self._done
        previous = done
        while not self._stop_event.wait(self.interval):
            now = signature(files)
            if now != done and now == previous:
                self._reload()
                after = self.project.files()
                # a save during the reload is seen at the next poll
                done = now if after == files else signature(after)
                files, now = after, done
            previous = now

    def _reload(self) -> None:
        started = time.monotonic()
        with warnings.catch_warnings():
            warnings.simplefilter("always", StoryboardWarning)  # shown on every reload
            ok = self.project.reload()
        stamp = time.strftime("%H:%M:%S")
        if ok:
            loaded = self.project.good
            self.hub.publish("reload", {"generation": loaded.generation})
            print(f"{stamp} reloaded {self.project.path} "
                  f"({time.monotonic() - started:.2f} s)", file=self.out, flush=True)
        else:
            errors = list(self.project.errors)
            self.hub.publish("error", {"errors": errors,
                                       "generation": self.project.good.generation})
            for error in errors:
                print(f"{stamp} {error['text']}", file=self.out, flush=True)
            print("  (the page shows the last good picture: fix it and save)",
                  file=self.out, flush=True)
