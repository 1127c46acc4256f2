"""A throw-away orthonetd for the report scripts: a fresh database in a temporary folder, a free
loopback port, stopped (SIGTERM) when the block ends.

    with scratch_daemon(build, ["--encoder", "cnn", ...]) as target:
        ...  # target is "127.0.0.1:PORT"
"""
import contextlib
import os
import socket
import subprocess
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def scratch_daemon(build, args):
    with tempfile.TemporaryDirectory() as tmp:
        port = free_port()
        daemon = subprocess.Popen(
            [os.path.join(build, "server/orthonetd"), "--listen", f"127.0.0.1:{port}",
             "--database", os.path.join(tmp, "scratch.db"), "--log-level", "warn"] + args,
            cwd=ROOT)
        try:
            time.sleep(3)  # start-up, and the CNN's first forward
            yield f"127.0.0.1:{port}"
        finally:
            daemon.terminate()
            daemon.wait()
