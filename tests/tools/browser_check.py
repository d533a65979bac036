#!/usr/bin/env python3
"""Opens an HTML page in headless Chromium (Debian's package) and checks what a user opening it first would see:
every image loads (the browser's own load, naturalWidth > 0), every local link resolves, nothing is logged as an
error on the console (script errors, failed resources), every image has alt text, no script opens a dialog (an injected alert), and at a laptop's width (1366 px)
the page does not scroll sideways and its text is at least 11 px. Writes a screenshot of that view.

Chromium is driven through the DevTools protocol on a pipe (--remote-debugging-pipe: NUL-separated JSON on fds 3
and 4), so nothing beyond Python's standard library and the browser is needed.

    browser_check.py PAGE.html SCREENSHOT.png [--width 1366] [--height 900]

Exit 0 when every check passes; 1 with one line per problem; 77 when Chromium is not installed.
"""
import argparse
import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.parse

CHECK_JS = r"""
JSON.stringify({
  images: Array.from(document.images).map(i => ({src: i.getAttribute('src'), url: i.src, complete: i.complete,
                                                 width: i.naturalWidth, alt: i.getAttribute('alt')})),
  links: Array.from(document.links).map(a => ({href: a.getAttribute('href'), url: a.href})),
  scrollWidth: document.documentElement.scrollWidth, innerWidth: window.innerWidth,
  minFont: Math.min(...Array.from(document.querySelectorAll('body *')).filter(e => e.childNodes.length &&
      Array.from(e.childNodes).some(n => n.nodeType === 3 && n.textContent.trim())).map(e =>
      parseFloat(getComputedStyle(e).fontSize))),
  title: document.title, text: document.body ? document.body.innerText.length : 0
})
"""


class Browser:
    def __init__(self, width, height):
        exe = shutil.which("chromium") or shutil.which("chromium-browser")
        if not exe:
            print("SKIP: Chromium is not installed (apt-get install chromium)")
            sys.exit(77)
        self.profile = tempfile.mkdtemp(prefix="browser_check_")
        to_chrome_r, self.to_chrome = os.pipe()
        self.from_chrome, from_chrome_w = os.pipe()
        # Chromium reads commands on fd 3 and writes replies on fd 4.
        def fds():
            os.dup2(to_chrome_r, 3)
            os.dup2(from_chrome_w, 4)
        args = [exe, "--headless=new", "--remote-debugging-pipe", "--disable-gpu", "--no-first-run",
                "--no-default-browser-check", "--allow-file-access-from-files", f"--user-data-dir={self.profile}",
                f"--window-size={width},{height}"]
        if os.geteuid() == 0:
            args.append("--no-sandbox")  # Chromium refuses to run as root with its sandbox
        self.proc = subprocess.Popen(args, pass_fds=(3, 4), preexec_fn=fds, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self.next_id, self.buffer, self.events = 0, b"", []

    def _read(self, timeout):
        import select
        end = time.time() + timeout
        while b"\0" not in self.buffer:
            left = end - time.time()
            if left <= 0 or not select.select([self.from_chrome], [], [], left)[0]:
                raise TimeoutError("Chromium did not answer")
            chunk = os.read(self.from_chrome, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the pipe")
            self.buffer += chunk
        msg, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(msg)

    def send(self, method, params=None, session=None, timeout=30):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self.to_chrome, json.dumps(msg).encode() + b"\0")
        while True:
            reply = self._read(timeout)
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_event(self, method, session, timeout=30):
        end = time.time() + timeout
        seen = 0
        while True:
            for e in self.events[seen:]:
                if e.get("method") == "Page.javascriptDialogOpening" and not e.get("handled"):
                    e["handled"] = True  # a script ran (an alert): dismiss it so the page can finish, and report it
                    self.send("Page.handleJavaScriptDialog", {"accept": False}, session=session)
                if e.get("method") == method:
                    return e
            seen = len(self.events)
            self.events.append(self._read(max(0.1, end - time.time())))

    def close(self):
        try:
            self.send("Browser.close", timeout=5)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        shutil.rmtree(self.profile, ignore_errors=True)


def local_path(url):
    p = urllib.parse.urlparse(url)
    return urllib.parse.unquote(p.path) if p.scheme == "file" else None


def check(page, shot, width, height):
    problems = []
    b = Browser(width, height)
    try:
        target = b.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        s = b.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            b.send(domain + ".enable", session=s)
        b.send("Page.navigate", {"url": "file://" + urllib.parse.quote(os.path.abspath(page))}, session=s)
        b.wait_event("Page.loadEventFired", s, timeout=60)
        time.sleep(0.3)  # late console messages
        info = json.loads(b.send("Runtime.evaluate", {"expression": CHECK_JS, "returnByValue": True},
                                 session=s)["result"]["value"])
        shot_data = b.send("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": False}, session=s)
        with open(shot, "wb") as f:
            f.write(base64.b64decode(shot_data["data"]))
        for e in b.events:
            m, p = e.get("method"), e.get("params", {})
            if m == "Page.javascriptDialogOpening":
                problems.append(f"a script opened a {p.get('type')} dialog: '{p.get('message')}'")
            elif m == "Runtime.exceptionThrown":
                problems.append("script error: " + p["exceptionDetails"].get("text", "") + " " +
                                str(p["exceptionDetails"].get("exception", {}).get("description", "")))
            elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                problems.append("console error: " + " ".join(str(a.get("value", a.get("description", ""))) for a in p["args"]))
            elif m == "Log.entryAdded" and p["entry"]["level"] == "error":
                problems.append("console error: " + p["entry"]["text"] + " " + p["entry"].get("url", ""))
            elif m == "Network.loadingFailed" and not p.get("canceled"):
                problems.append("failed to load: " + p.get("errorText", ""))
    finally:
        b.close()
    for img in info["images"]:
        if not img["complete"] or img["width"] == 0:
            problems.append(f"image {img['src']} did not load")
        if not (img["alt"] or "").strip():
            problems.append(f"image {img['src']} has no alt text")
    for a in info["links"]:
        path = local_path(a["url"])
        if path is not None and not os.path.exists(path):
            problems.append(f"link {a['href']} does not resolve ({path})")
    if info["scrollWidth"] > info["innerWidth"]:
        problems.append(f"at {width} px the page scrolls sideways (content {info['scrollWidth']} px wide)")
    if info["minFont"] < 11:
        problems.append(f"text as small as {info['minFont']} px")
    if not info["title"] or info["text"] < 50:
        problems.append(f"no title or almost no text (title '{info['title']}', {info['text']} characters)")
    print(f"{page}: {len(info['images'])} images, {len(info['links'])} links, {info['scrollWidth']} px wide at {width}, "
          f"smallest text {info['minFont']} px; screenshot {shot}")
    return problems


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("page")
    ap.add_argument("screenshot")
    ap.add_argument("--width", type=int, default=1366)
    ap.add_argument("--height", type=int, default=900)
    a = ap.parse_args()
    problems = check(a.page, a.screenshot, a.width, a.height)
    for p in problems:
        print(f"FAIL: {a.page}: {p}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
