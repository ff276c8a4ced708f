"""meshcat's server, started by nasmc on the loopback interface only and killed when done.

meshcat keeps a scene in a server process, which hands back the whole page through
:meth:`meshcat.Visualizer.static_html`. nasmc starts that server itself, bound to 127.0.0.1
(meshcat 0.3.2 would listen on every interface), and kills it, waiting for it to exit, as soon
as the page is received (or the live viewer is closed).
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import tempfile
import threading
import warnings
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from ...errors import AnimationError

if TYPE_CHECKING:
    import meshcat

#: Seconds to wait for the meshcat server to start and to answer a request.
SERVER_TIMEOUT = 60.0

# Runs meshcat's server with its web server bound to 127.0.0.1 (its zmq socket already is), and
# exits when its standard input closes: when nasmc closes it, or ends in any way.
SERVER_SCRIPT = """
import os
import sys
import threading

import tornado.web
from meshcat.servers import zmqserver


def _exit_with_parent():
    sys.stdin.buffer.read()
    os._exit(0)


threading.Thread(target=_exit_with_parent, daemon=True).start()

_listen = tornado.web.Application.listen


def _listen_on_loopback(self, port, address=None, **kwargs):
    return _listen(self, port, "127.0.0.1", **kwargs)


tornado.web.Application.listen = _listen_on_loopback
zmqserver.main()
"""


@contextlib.contextmanager
def meshcat_server() -> Iterator[tuple[meshcat.Visualizer, str]]:
    """Start meshcat's server on 127.0.0.1 and connect to it; kill it on exit.

    Yields:
        The visualizer and the server's web address.

    Raises:
        AnimationError: The server did not start, or did not answer a request, within
            SERVER_TIMEOUT.
    """
    import_quietly()
    import meshcat
    import zmq
    from meshcat.visualizer import ViewerWindow

    with tempfile.TemporaryFile() as errors:
        process = subprocess.Popen(
            [sys.executable, "-u", "-c", SERVER_SCRIPT],
            stdin=subprocess.PIPE,  # the server exits when this closes, even if nasmc is killed
            stdout=subprocess.PIPE,
            stderr=errors,
            start_new_session=True,
        )
        visualizer = None
        try:
            zmq_url, web_url = server_addresses(process, errors)
            # ViewerWindow(zmq_url, start_server=False) would print the URL and open two sockets.
            window = ViewerWindow.__new__(ViewerWindow)
            window.server_proc, window.zmq_url, window.web_url = None, zmq_url, web_url
            window.connect_zmq()
            visualizer = meshcat.Visualizer(window=window)
            socket = window.zmq_socket
            socket.setsockopt(zmq.RCVTIMEO, int(1000 * SERVER_TIMEOUT))
            socket.setsockopt(zmq.SNDTIMEO, int(1000 * SERVER_TIMEOUT))
            socket.setsockopt(zmq.LINGER, 0)
            yield visualizer, web_url
        except zmq.error.Again:
            raise AnimationError(
                f"meshcat's server did not answer within {SERVER_TIMEOUT:g} s; try again (the machine may be busy)"
            ) from None
        finally:
            if visualizer is not None:
                visualizer.window.zmq_socket.close(linger=0)
            process.kill()
            process.wait()
            for pipe in (process.stdin, process.stdout):
                if pipe is not None:
                    pipe.close()


def import_quietly() -> None:
    """Import meshcat and Pinocchio's viewer without their deprecation notes (pyzmq's ioloop)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat.animation
        import meshcat.geometry
        import meshcat.visualizer  # noqa: F401
        import pinocchio.visualize  # noqa: F401


def server_addresses(process: subprocess.Popen, errors: Any) -> tuple[str, str]:
    """Read the zmq and web addresses meshcat's server prints when it is ready."""
    lines: list[str] = []

    def read() -> None:
        assert process.stdout is not None
        for raw in process.stdout:
            line = raw.decode("utf-8", "replace").strip()
            lines.append(line)
            if line.startswith("web_url="):
                return

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(SERVER_TIMEOUT)
    found = dict(line.split("=", 1) for line in lines if "=" in line)
    if "zmq_url" not in found or "web_url" not in found:
        try:  # its output ended: it exits (or has exited); give it a moment to be reaped
            exited = process.wait(timeout=5.0) if not reader.is_alive() else process.poll()
        except subprocess.TimeoutExpired:
            exited = None
        process.kill()
        process.wait()
        errors.seek(0)
        last = errors.read().decode("utf-8", "replace").strip().splitlines()[-1:] or ["no message"]
        what = f"exited with status {exited}" if exited is not None else f"did not start within {SERVER_TIMEOUT:g} s"
        raise AnimationError(
            f"meshcat's server {what} ({last[0]}); check that meshcat is installed "
            "(`pip install meshcat`) and that ports from 6000 and 7000 up on 127.0.0.1 are free"
        )
    return found["zmq_url"], found["web_url"]
