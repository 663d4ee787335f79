"""`animator preview`: a page on this machine to scrub, play and inspect a storyboard
while it is being written.

    serve(path, host="127.0.0.1", port=None, open_browser=True)

Every picture on the page is the real renderer's frame (`animator.render_frame`), sent
as PNG; the curves are `Timeline.sample`; the words under the pointer are `explain`.
The server watches the storyboard and its files and tells the page to reload on a save.

One module per job:
  project.py  the storyboard as last loaded (and the errors of a bad save), its
              timelines at the sizes the page asks for
  data.py     what the API answers, as plain JSON-ready data
  params.py   the API's query parameters, checked (400 with a message otherwise)
  png.py      frames as PNG, fast (unfiltered rows, zlib level 1)
  gate.py     one render at a time; per client, the newest waiting request wins
  events.py   server-sent events to every open page
  watcher.py  polls the storyboard's files; reloads the project after a save
  server.py   the HTTP server: the Host check, the routes, the page's assets, serve()
  static/     the page itself: plain HTML, CSS and JavaScript (no build step)
The API is documented in docs/preview.md.
"""
from __future__ import annotations

__all__ = ["serve"]


def __getattr__(name: str):
    if name == "serve":
        from animator.preview.server import serve

        return serve
    raise AttributeError(f"module 'animator.preview' has no attribute '{name}'")
