#!/usr/bin/env python3
"""Opens imu-calib's HTML reports in headless Chromium, as a user's browser would, and checks
what the user sees.

For each page: no request leaves it (every request Chromium makes is the page itself), no
console message or uncaught exception, every section and every figure renders (its
screenshot differs from the page's background), it fits a phone's width and prints, and, for a calibration page given with its
JSON report (`PAGE.html=REPORT.json`), the comparison table's text as rendered equals the
JSON report's numbers to the printed precision. Prints each page's size and render time.

Chromium is driven over the DevTools protocol on a pipe (`--remote-debugging-pipe`: JSON
messages ending in NUL on file descriptors 3 and 4), so nothing beyond the Python standard
library and Pillow (to read the screenshots) is needed, and no port is opened.

    report_in_browser.py [--chromium /usr/bin/chromium] [--shots DIR]
        [--screenshot OUT.png] PAGE.html[=REPORT.json] ...

`--screenshot` writes the first page's top (its timeline and table) as a PNG, for the README.
"""

import argparse
import base64
import io
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

from PIL import Image

WIDTH, HEIGHT = 1200, 900


class Browser:
    """One headless Chromium, one page, driven over the DevTools pipe."""

    def __init__(self, chromium):
        self.user_dir = tempfile.TemporaryDirectory()
        to_chrome_r, self.to_chrome = os.pipe()
        self.from_chrome, from_chrome_w = os.pipe()
        # Chromium reads commands on fd 3 and writes answers on fd 4. The child closes
        # inherited descriptors before `preexec_fn` runs only with `close_fds`, which would
        # close 3 and 4 after it: the pipes are moved in place and nothing else is closed.
        def fds():
            # Through spare descriptors first: a pipe end may already be 3 or 4.
            r, w = os.dup(to_chrome_r), os.dup(from_chrome_w)
            os.dup2(r, 3)
            os.dup2(w, 4)
            os.set_inheritable(3, True)
            os.set_inheritable(4, True)

        self.proc = subprocess.Popen(
            [
                chromium,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--disable-extensions",
                "--hide-scrollbars",
                # The network is off for the page: no name resolves, no proxy answers (a
                # request would still be seen, and is a failure).
                "--host-resolver-rules=MAP * ~NOTFOUND",
                "--proxy-server=127.0.0.1:9",
                f"--user-data-dir={self.user_dir.name}",
                "--remote-debugging-pipe",
                "about:blank",
            ],
            preexec_fn=fds,
            close_fds=False,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self.buf = b""
        self.next_id = 0
        self.events = []
        targets = self.call("Target.getTargets")["targetInfos"]
        page = next(t for t in targets if t["type"] == "page")
        self.session = self.call(
            "Target.attachToTarget", targetId=page["targetId"], flatten=True
        )["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable", session=True)
        self.call(
            "Emulation.setDeviceMetricsOverride",
            session=True,
            width=WIDTH,
            height=HEIGHT,
            deviceScaleFactor=1,
            mobile=False,
        )

    def _read(self):
        while b"\0" not in self.buf:
            chunk = os.read(self.from_chrome, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed its pipe")
            self.buf += chunk
        msg, self.buf = self.buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method, session=False, **params):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params}
        if session:
            msg["sessionId"] = self.session
        os.write(self.to_chrome, json.dumps(msg).encode() + b"\0")
        while True:
            m = self._read()
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            if "method" in m:
                self.events.append(m)

    def wait_for(self, event, timeout_s=60):
        start = time.monotonic()
        while time.monotonic() - start < timeout_s:
            for i, e in enumerate(self.events):
                if e["method"] == event:
                    return self.events.pop(i)
            self.events.append(self._read())
        raise RuntimeError(f"no {event} within {timeout_s} s")

    def eval(self, js):
        r = self.call(
            "Runtime.evaluate", session=True, expression=js, returnByValue=True
        )
        if "exceptionDetails" in r:
            raise RuntimeError(f"{js}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def shot(self, rect):
        data = self.call(
            "Page.captureScreenshot",
            session=True,
            format="png",
            captureBeyondViewport=True,
            clip={**rect, "scale": 1},
        )["data"]
        return Image.open(io.BytesIO(base64.b64decode(data))).convert("RGB")

    def close(self):
        try:
            self.call("Browser.close")
        except RuntimeError:
            pass
        self.proc.wait(timeout=30)
        self.user_dir.cleanup()


def drawn_fraction(img):
    """The fraction of pixels that differ from the image's most common colour (its
    background)."""
    colours = img.getcolors(maxcolors=1 << 24)
    background = max(colours)[1]
    total = img.width * img.height
    same = sum(n for n, c in colours if c == background)
    return 1.0 - same / total


RECTS_JS = """
(sel) => [...document.querySelectorAll(sel)].map(e => {
  const r = e.getBoundingClientRect();
  return {name: e.id || e.closest('section')?.id || e.tagName, x: r.x + scrollX, y: r.y + scrollY,
          width: r.width, height: r.height};
})
"""

TABLE_JS = """
(() => {
  const fits = [...document.querySelectorAll('#comparison thead th[data-fit]')].map(h => h.dataset.fit);
  const rows = [...document.querySelectorAll('#comparison tr[data-param]')].map(r => ({
    name: r.dataset.param,
    cells: [...r.querySelectorAll('td')].slice(2).map(c => c.innerText),
  }));
  return {fits, rows};
})()
"""


def near(shown, value):
    """Whether a number as the table prints it is `value` to its printed precision (half a
    unit of the last digit)."""
    shown = shown.strip().replace("\u2212", "-")
    x = float(shown)
    if "e" in shown.lower():
        mantissa = shown.lower().split("e")[0]
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        half = 0.50001 * 10 ** (-decimals) * 10 ** int(shown.lower().split("e")[1])
    else:
        decimals = len(shown.split(".")[1]) if "." in shown else 0
        half = 0.50001 * 10 ** (-decimals)
    return abs(x - value) <= half


def check_table(b, report_path):
    report = json.loads(pathlib.Path(report_path).read_text())
    reports = report if isinstance(report, list) else [report]
    fits = [f for r in reports for f in r["fits"]]
    table = b.eval(TABLE_JS)
    problems = []
    tags = [f"{f['method']}/{f['input']}" for f in fits]
    if table["fits"] != tags:
        problems.append(f"table fits {table['fits']} != JSON fits {tags}")
        return problems, 0
    checked = 0
    for row in table["rows"]:
        for text, fit in zip(row["cells"], fits):
            # A fit that ran carries its estimate's fields; one that could not, its error.
            est = fit if "parameters" in fit else None
            if not est:
                if text.strip() != "\u2014":
                    problems.append(f"{row['name']} of a fit that did not run shows {text!r}")
                continue
            p, s = est["parameters"][row["name"]], est["std"][row["name"]]
            shown_p, _, shown_s = text.partition(" \u00b1 ")
            if not (near(shown_p, p) and near(shown_s, s)):
                problems.append(
                    f"{row['name']} of {fit['method']}/{fit['input']}: shown {text!r}, JSON {p} \u00b1 {s}"
                )
            else:
                checked += 1
    return problems, checked


def check_page(b, page, report, shots):
    url = pathlib.Path(page).resolve().as_uri()
    b.events.clear()
    start = time.monotonic()
    b.call("Page.navigate", session=True, url=url)
    b.wait_for("Page.loadEventFired")
    load_s = time.monotonic() - start
    # Every section, the closed ones opened (a reader opens them; print shows them).
    b.eval("document.querySelectorAll('details').forEach(d => d.open = true)")
    b.eval("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    problems = []
    for e in b.events:
        m, p = e["method"], e.get("params", {})
        if m == "Network.requestWillBeSent" and p["request"]["url"] != url:
            problems.append(f"a request leaves the page: {p['request']['url']}")
        elif m == "Runtime.consoleAPICalled":
            problems.append(f"console {p['type']}: {p.get('args')}")
        elif m == "Runtime.exceptionThrown":
            problems.append(f"exception: {p['exceptionDetails']}")
        elif m == "Log.entryAdded":
            problems.append(f"log {p['entry']['level']}: {p['entry']['text']}")
    sections = b.eval(f"({RECTS_JS})('section[id]')")
    if not sections:
        problems.append("the page has no sections")
    for s in sections:
        img = b.shot(s)
        f = drawn_fraction(img)
        if f < 0.005:
            problems.append(f"section {s['name']} is blank ({f:.4f} of its pixels drawn)")
        if shots:
            img.save(pathlib.Path(shots) / f"{pathlib.Path(page).stem}-{s['name']}.png")
    figures = b.eval(f"({RECTS_JS})('figure')")
    for i, fig in enumerate(figures):
        if fig["width"] < 10 or fig["height"] < 10:
            problems.append(f"figure {i} ({fig['name']}) has no size: {fig}")
            continue
        f = drawn_fraction(b.shot(fig))
        if f < 0.02:
            problems.append(f"figure {i} ({fig['name']}) is blank ({f:.4f} of its pixels drawn)")
    # On a phone (390 px wide) the page does not overflow sideways (wide tables scroll in
    # their own box), and it prints.
    b.call("Emulation.setDeviceMetricsOverride", session=True, width=390, height=844,
           deviceScaleFactor=1, mobile=True)
    wide = b.eval("document.documentElement.scrollWidth")
    b.call("Emulation.setDeviceMetricsOverride", session=True, width=WIDTH, height=HEIGHT,
           deviceScaleFactor=1, mobile=False)
    if wide > 391:
        problems.append(f"on a 390 px phone the page is {wide} px wide")
    pdf = base64.b64decode(b.call("Page.printToPDF", session=True)["data"])
    pages = pdf.count(b"/Type /Page") - pdf.count(b"/Type /Pages")
    if not pdf.startswith(b"%PDF") or pages < 1:
        problems.append("the page does not print")
    checked = 0
    if report:
        more, checked = check_table(b, report)
        problems += more
        if checked == 0 and not more:
            problems.append("the comparison table has no numbers")
    size = os.path.getsize(page)
    print(
        f"{page}: {size / 1e3:.0f} kB, loaded in {load_s * 1e3:.0f} ms; "
        f"{len(sections)} sections, {len(figures)} figures rendered, prints on {pages} pages"
        + (f"; {checked} table cells equal the JSON report's" if report else "")
    )
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    ap.add_argument("--shots", help="write each section's screenshot here")
    ap.add_argument("--screenshot", help="write the first page's top here (PNG)")
    ap.add_argument("pages", nargs="+", help="PAGE.html or PAGE.html=REPORT.json")
    args = ap.parse_args()
    b = Browser(args.chromium)
    failed = False
    try:
        for i, spec in enumerate(args.pages):
            page, _, report = spec.partition("=")
            problems = check_page(b, page, report or None, args.shots)
            for p in problems:
                print(f"  {page}: {p}", file=sys.stderr)
            failed |= bool(problems)
            if i == 0 and args.screenshot:
                # The heading, the timeline and the table, as a reader first sees them.
                b.eval("document.querySelectorAll('details').forEach(d => d.open = false)")
                top = b.eval(
                    "document.querySelector('#poses')?.getBoundingClientRect().top + scrollY"
                )
                b.shot({"x": 0, "y": 0, "width": WIDTH, "height": min(top or 1400, 1800)}).save(
                    args.screenshot, optimize=True
                )
    finally:
        b.close()
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
