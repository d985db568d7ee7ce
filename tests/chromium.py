# SPDX-License-Identifier: Apache-2.0
"""Screenshots of a page in headless Chromium, for the viewer's browser tests.

Chromium is driven over its DevTools protocol rather than with ``--screenshot``: a Meshcat page
receives its scene over a websocket after the page has loaded, which ``--screenshot`` does not
wait for, so the capture is taken after a real-time wait.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

from websockets.sync.client import connect

INSTALL_HINT = "install it with: apt-get install chromium (Debian) - .ci/run does"


def chromium_path() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(url: str, out_png: Path, wait_s: float = 3.0, size=(1024, 768)) -> Path:
    """Load ``url``, wait ``wait_s`` seconds of real time, save a PNG of the viewport."""
    exe = chromium_path()
    if exe is None:
        raise FileNotFoundError(f"chromium not found; {INSTALL_HINT}")
    # Chromium's helper processes may still write into the profile while it is removed: they
    # are ended with their process group, and what they leave is not the test's failure
    with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
        proc = subprocess.Popen(
            [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
             "--remote-debugging-port=0", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            start_new_session=True)
        try:
            page = _page_target(_devtools_port(proc))
            with connect(page["webSocketDebuggerUrl"], max_size=None) as ws:
                _call(ws, 1, "Page.navigate", {"url": url})
                time.sleep(wait_s)
                shot = _call(ws, 2, "Page.captureScreenshot", {"format": "png"})
            out_png = Path(out_png)
            out_png.write_bytes(base64.b64decode(shot["data"]))
            return out_png
        finally:
            _end_group(proc)


def _end_group(proc: subprocess.Popen) -> None:
    """End Chromium and its helper processes (its session's process group)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        try:
            proc.wait(timeout=10)
            break
        except subprocess.TimeoutExpired:
            continue
    # the helpers may outlive the main process by a moment
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.05)


def _devtools_port(proc: subprocess.Popen, timeout_s: float = 30.0) -> int:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        match = re.search(r"DevTools listening on ws://[^:]+:(\d+)/", line)
        if match:
            return int(match.group(1))
        if not line and proc.poll() is not None:
            break
    raise RuntimeError("chromium did not open its DevTools port")


def _page_target(port: int, timeout_s: float = 30.0) -> dict:
    """The DevTools target of the open tab; the endpoint may answer only a moment after the
    port is announced, so it is polled (directly: no proxy applies to localhost)."""
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            with opener.open(f"http://127.0.0.1:{port}/json/list", timeout=10) as response:
                pages = [t for t in json.load(response) if t["type"] == "page"]
            if pages:
                return pages[0]
        except OSError:
            if time.monotonic() > deadline:
                raise
        if time.monotonic() > deadline:
            raise RuntimeError("chromium lists no page to load the URL in")
        time.sleep(0.2)


def _call(ws, call_id: int, method: str, params: dict) -> dict:
    ws.send(json.dumps({"id": call_id, "method": method, "params": params}))
    while True:
        message = json.loads(ws.recv(timeout=30))
        if message.get("id") == call_id:
            if "error" in message:
                raise RuntimeError(f"{method}: {message['error']}")
            return message["result"]
