"""Open a local page in headless Chromium and read it back: a screenshot, the page's own status element, the
script errors, the real (not virtual) time it took. Standard library only: the DevTools protocol over
``--remote-debugging-pipe`` (file descriptors 3 and 4, NUL-separated JSON), no websocket client, no driver.

Used by ``tests/test_viewer.py`` (the viewer opens with no script error and draws) and ``bench/bench_viewer.py``
(its size and load time). Needs the Debian package ``chromium`` (``apt-get install -y chromium``)."""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
         "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--disable-extensions", "--mute-audio", "--hide-scrollbars"]


class BrowserError(RuntimeError):
    pass


class Chromium:
    """``with Chromium() as b: b.open(url, ...)``: one headless browser, one page, driven over a pipe."""

    def __init__(self, binary: str = CHROMIUM, width: int = 1400, height: int = 820):
        if not Path(binary).exists():
            raise BrowserError(f"{binary}: not installed (apt-get install -y chromium)")
        self.profile = tempfile.mkdtemp(prefix="srl-chromium-")
        to_child_r, self._to_child = os.pipe()
        self._from_child, from_child_w = os.pipe()

        def fds():  # the child's fd 3 reads our commands, fd 4 writes its answers (via fds >= 10: no clobbering)
            a, b = fcntl.fcntl(to_child_r, fcntl.F_DUPFD, 10), fcntl.fcntl(from_child_w, fcntl.F_DUPFD, 10)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen(
            [binary, *FLAGS, f"--user-data-dir={self.profile}", f"--window-size={width},{height}",
             "--remote-debugging-pipe", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, preexec_fn=fds,
            pass_fds=(3, 4))
        os.close(to_child_r)
        os.close(from_child_w)
        self._buf, self._id, self.events = b"", 0, []
        self.session = None
        self.width, self.height = width, height

    # -- the protocol
    def _send(self, method: str, params: dict | None = None, session: str | None = None) -> int:
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._to_child, json.dumps(msg).encode() + b"\0")
        return self._id

    def _read(self, timeout: float) -> dict | None:
        while b"\0" not in self._buf:
            r, _, _ = select.select([self._from_child], [], [], timeout)
            if not r:
                return None
            chunk = os.read(self._from_child, 1 << 20)
            if not chunk:
                raise BrowserError("chromium closed the pipe: " + self._stderr_tail())
            self._buf += chunk
        raw, self._buf = self._buf.split(b"\0", 1)
        return json.loads(raw)

    def call(self, method: str, params: dict | None = None, timeout: float = 30.0, session: str | None = "page"):
        sid = self._send(method, params, self.session if session == "page" else session)
        end = time.monotonic() + timeout
        while True:
            msg = self._read(max(0.0, end - time.monotonic()))
            if msg is None:
                raise BrowserError(f"{method}: no answer in {timeout} s")
            if msg.get("id") == sid:
                if "error" in msg:
                    raise BrowserError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            if "method" in msg:
                self.events.append(msg)

    def _stderr_tail(self) -> str:
        try:
            self.proc.kill()
            return self.proc.stderr.read().decode(errors="replace")[-2000:]
        except Exception:  # noqa: BLE001
            return ""

    # -- pages
    def open(self, url: str, ready_js: str, timeout: float = 60.0) -> dict:
        """Navigate to ``url`` and wait until the expression ``ready_js`` is truthy (or ``timeout``).
        Returns {"value": ready_js's value, "seconds": wall time from navigation, "errors": script errors and
        console errors, "remote_requests": what it fetched beyond file: and data: URLs}."""
        if self.session is None:
            targets = self.call("Target.getTargets", session=None)["targetInfos"]
            page = next(t for t in targets if t["type"] == "page")
            self.session = self.call("Target.attachToTarget", {"targetId": page["targetId"], "flatten": True},
                                     session=None)["sessionId"]
            for m in ("Runtime.enable", "Page.enable", "Log.enable", "Network.enable"):
                self.call(m)
            self.call("Emulation.setDeviceMetricsOverride", {"width": self.width, "height": self.height,
                                                             "deviceScaleFactor": 1, "mobile": False})
        self.events.clear()
        cpu0 = self.cpu_seconds()
        t0 = time.monotonic()
        self.call("Page.navigate", {"url": url})
        value = None
        while time.monotonic() - t0 < timeout:
            res = self.call("Runtime.evaluate", {"expression": ready_js, "returnByValue": True})
            value = res.get("result", {}).get("value")
            if value:
                break
            time.sleep(0.05)
        return {"value": value, "seconds": time.monotonic() - t0, "cpu_seconds": self.cpu_seconds() - cpu0,
                "errors": self.errors(),
                "remote_requests": self.remote_requests()}

    def cpu_seconds(self) -> float:
        """CPU time (user + system) used so far by the browser and all its child processes (renderer, GPU
        process with the software WebGL): on a busy machine a better measure of the page's cost than wall time."""
        tick = os.sysconf("SC_CLK_TCK")
        children: dict[int, list[int]] = {}
        stats: dict[int, float] = {}
        for d in os.listdir("/proc"):
            if not d.isdigit():
                continue
            try:
                fields = Path(f"/proc/{d}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            children.setdefault(int(fields[1]), []).append(int(d))  # fields[1]: the parent pid
            stats[int(d)] = (int(fields[11]) + int(fields[12])) / tick  # utime, stime
        total, todo = 0.0, [self.proc.pid]
        while todo:
            pid = todo.pop()
            total += stats.get(pid, 0.0)
            todo += children.get(pid, [])
        return total

    def remote_requests(self) -> list[str]:
        """URLs the page requested since the last navigation other than file: and data: ones (an offline page
        has none)."""
        urls = [e["params"].get("request", {}).get("url", "") for e in self.events
                if e.get("method") == "Network.requestWillBeSent"]
        return [u for u in urls if not u.startswith(("file:", "data:", "about:"))]

    def errors(self) -> list[str]:
        """Uncaught exceptions and console.error / error-level log entries seen since the last navigation
        (WebGL driver performance notes excluded)."""
        out = []
        for e in self.events:
            m, p = e.get("method"), e.get("params", {})
            if m == "Runtime.exceptionThrown":
                d = p.get("exceptionDetails", {})
                out.append(d.get("exception", {}).get("description") or d.get("text", "exception"))
            elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append(" ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
            elif m == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                text = p["entry"].get("text", "")
                if "GPU stall" not in text and "GL Driver Message" not in text:
                    out.append(text)
        return out

    def evaluate(self, js: str):
        return self.call("Runtime.evaluate", {"expression": js, "returnByValue": True}).get("result", {}).get("value")

    def screenshot(self, path: str | Path) -> Path:
        data = self.call("Page.captureScreenshot", {"format": "png"})["data"]
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(base64.b64decode(data))
        return path

    def close(self):
        try:
            self._send("Browser.close")
            self.proc.wait(timeout=10)
        except Exception:  # noqa: BLE001
            self.proc.kill()
            self.proc.wait()
        for fd in (self._to_child, self._from_child):
            try:
                os.close(fd)
            except OSError:
                pass
        if self.proc.stderr:
            self.proc.stderr.close()
        shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


VIEWER_READY = ("(function(){var s=document.getElementById('viewer-status');"
                "return s && s.getAttribute('data-state') !== 'loading' ? {state: s.getAttribute('data-state'), "
                "text: s.textContent, load_ms: Number(s.getAttribute('data-load-ms')), "
                "selftest_ms: Number(s.getAttribute('data-selftest-ms')), "
                "redraw_ms: Number(s.getAttribute('data-redraw-ms')), "
                "marks: JSON.parse(s.getAttribute('data-marks') || '{}'), "
                "frame_pixel: s.getAttribute('data-frame-pixel'), "
                "traverse: JSON.parse(s.getAttribute('data-traverse') || 'null'), "
                "legend: document.getElementById('viewer-legend').textContent} : null})()")


def open_viewer(path: str | Path, screenshot: str | Path | None = None, selftest: bool = True, point: int = 0,
                timeout: float = 60.0, **kw) -> dict:
    """Open ``viewer.html`` (:mod:`srl.report.viewer`) in a fresh headless Chromium; with ``selftest`` the page hovers
    and selects its point number ``point`` itself (``#selftest&point=i``) and moves its first traversal slider from
    low to high. Returns the page's status ({state, text, load_ms (performance.now() at ready: from navigation, real
    time), selftest_ms, redraw_ms (both views redrawn once), marks, frame_pixel, traverse: the decoded and nearest
    frames before and after}), the errors, the remote requests, the wall and CPU seconds; ``screenshot``: a PNG of the
    page once ready."""
    url = Path(path).resolve().as_uri() + (f"#selftest&point={point}" if selftest else "")
    with Chromium(**kw) as b:
        res = b.open(url, VIEWER_READY, timeout=timeout)
        if screenshot is not None:  # also when not ready: it shows what went wrong
            time.sleep(0.3)  # let the last frame reach the compositor
            res["screenshot"] = str(b.screenshot(screenshot))
    status = res.pop("value") or {"state": "timeout", "text": f"not ready after {timeout} s"}

    return {**status, **res}
