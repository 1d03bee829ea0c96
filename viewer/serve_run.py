#!/usr/bin/python3
"""Serves exo-view on localhost: the built page at /, exported runs at /runs/0/, /runs/1/.

    serve_run.py --dist DIR --run EXPORT_DIR [--run EXPORT_DIR2] [--port N] [--host 127.0.0.1]
                 [--ghost-offset M]

Prints `exo-view: http://HOST:PORT/?run=runs/0/[&ghost=runs/1/]` once it listens (port 0 = any
free port), then serves until interrupted. Only the loopback address is served by default.
"""

import argparse
import functools
import http.server
import pathlib
import posixpath
import sys
import urllib.parse


class Handler(http.server.SimpleHTTPRequestHandler):
    # Keep-alive: the page fetches one file per column (~80), over the browser's six connections.
    protocol_version = "HTTP/1.1"
    # Headers and body leave at once: with Nagle on, each small response on a kept-alive
    # connection waits for the browser's delayed ACK (40 ms here, x 80 columns).
    disable_nagle_algorithm = True

    def __init__(self, *args, roots, **kwargs):
        self.roots = roots  # URL prefix -> folder, longest first
        super().__init__(*args, **kwargs)

    def translate_path(self, path):
        path = posixpath.normpath(urllib.parse.unquote(urllib.parse.urlsplit(path).path))
        for prefix, folder in self.roots:
            if path == prefix.rstrip("/") or path.startswith(prefix):
                rest = path[len(prefix):].lstrip("/")
                parts = [p for p in rest.split("/") if p not in ("", ".", "..")]
                return str(folder.joinpath(*parts))
        return str(self.roots[-1][1] / "__none__")

    def copyfile(self, source, outputfile):
        # The kernel copies the file to the socket (sendfile), not Python in 64 KiB chunks.
        outputfile.flush()
        self.connection.sendfile(source)

    def end_headers(self):
        self.send_header("Cache-Control", "no-store")
        super().end_headers()

    def log_message(self, fmt, *args):  # quiet: a page load is ~10 requests
        pass


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--dist", type=pathlib.Path, required=True)
    parser.add_argument("--run", type=pathlib.Path, action="append", required=True)
    parser.add_argument("--port", type=int, default=8077)
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--ghost-offset", type=float, default=0.0,
                        help="draw the ghost this many metres to the subject's right [m]")
    args = parser.parse_args(argv)
    if not (args.dist / "index.html").exists():
        print(f"serve_run: {args.dist}/index.html: not built (cmake --build build --target "
              "exo_view)", file=sys.stderr)
        return 2
    roots = [(f"/runs/{i}/", r.resolve()) for i, r in enumerate(args.run)]
    roots.append(("/", args.dist.resolve()))
    server = http.server.ThreadingHTTPServer((args.host, args.port),
                                             functools.partial(Handler, roots=roots))
    query = "run=runs/0/" + ("&ghost=runs/1/" if len(args.run) > 1 else "")
    if len(args.run) > 1 and args.ghost_offset:
        query += f"&ghost_offset={args.ghost_offset:g}"
    print(f"exo-view: http://{args.host}:{server.server_address[1]}/?{query}", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
