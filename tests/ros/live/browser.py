"""Headless Chromium (Debian's package) driven over the DevTools protocol: open a page, wait for
its title to say something, take a screenshot. Only `websockets` is needed."""
import asyncio
import base64
import json
import os
import shutil
import socket
import subprocess
import tempfile
import time
import urllib.request

import websockets

# Flags for this machine's closed network: no background fetches, a fresh profile.
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--hide-scrollbars"]


def chromium():
    """The Chromium binary, or None."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Browser:
    def __init__(self, size=(512, 512)):
        binary = chromium()
        if binary is None:
            raise RuntimeError("no chromium: launch_scripts/setup_browser.sh installs Debian's package")
        self.port = _free_port()
        self.profile = tempfile.mkdtemp(prefix="tql_chromium_")
        self.proc = subprocess.Popen(
            [binary, *FLAGS, f"--remote-debugging-port={self.port}",
             f"--user-data-dir={self.profile}", f"--window-size={size[0]},{size[1]}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self._id = 0

    def _page_ws(self, timeout=30.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{self.port}/json", timeout=2) as r:
                    pages = [p for p in json.load(r) if p.get("type") == "page"]
                if pages:
                    return pages[0]["webSocketDebuggerUrl"]
            except OSError:
                pass
            time.sleep(0.2)
        raise RuntimeError("chromium's DevTools endpoint never answered")

    async def _call(self, ws, method, **params):
        self._id += 1
        await ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:
            msg = json.loads(await ws.recv())
            if msg.get("id") == self._id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})

    async def screenshot(self, url, title_ok, timeout=20.0, size=(512, 512)):
        """Opens `url`, waits until `title_ok(title)` holds, and returns (title, PNG bytes)."""
        async with websockets.connect(self._page_ws(), max_size=None) as ws:
            await self._call(ws, "Page.enable")
            await self._call(ws, "Emulation.setDeviceMetricsOverride", width=size[0], height=size[1],
                             deviceScaleFactor=1, mobile=False)
            await self._call(ws, "Page.navigate", url=url)
            deadline = time.time() + timeout
            title = ""
            while time.time() < deadline:
                r = await self._call(ws, "Runtime.evaluate", expression="document.title")
                title = r.get("result", {}).get("value", "")
                if title_ok(title):
                    break
                await asyncio.sleep(0.2)
            shot = await self._call(ws, "Page.captureScreenshot", format="png")
            return title, base64.b64decode(shot["data"])

    def close(self):
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        shutil.rmtree(self.profile, ignore_errors=True)
