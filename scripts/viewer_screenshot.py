"""Screenshots of the rerun web viewer on a recording, in headless Chromium.

    python scripts/viewer_screenshot.py run.rrd out.png 90          # -> out_0.png after 90 s
    python scripts/viewer_screenshot.py run.rrd out.png 60,120      # -> out_0.png, out_1.png

Setup (neither is a dependency of bt-clutter; docs/viewer.md, "Screenshots"):
``apt-get install -y chromium`` and ``pip install -e '.[viewer]'`` (playwright,
driving Debian's Chromium: no browser download). The viewer (``rerun --web-viewer``)
is bound to 127.0.0.1 on ``--grpc-port`` / ``--web-port``; the software
rasterizer loads a recording slowly (25-35 s on a quiet 2-core machine, minutes
on a loaded one) and opens playing at the last tick: wait until it got there.
Comma-separated waits give one screenshot each (``out_0.png``, ``out_1.png``);
``--click X,Y`` clicks there before the last one (a tab, say).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from urllib.parse import quote

from playwright.sync_api import sync_playwright

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("rrd")
parser.add_argument("out", help="PNG path; _0, _1, ... is added per wait")
parser.add_argument("waits", help="seconds after opening the page, comma-separated")
parser.add_argument("--click", default="", help="X,Y: click there before the last screenshot")
parser.add_argument("--grpc-port", type=int, default=9877)
parser.add_argument("--web-port", type=int, default=9091)
parser.add_argument("--size", default="1600x1000", help="viewport WIDTHxHEIGHT")
parser.add_argument("--timeout", type=float, default=240.0,
                    help="seconds a screenshot may take (the software rasterizer is slow)")
args = parser.parse_args()

waits = [float(w) for w in args.waits.split(",")]
width, height = (int(v) for v in args.size.split("x"))
env = dict(os.environ, BROWSER="/bin/true")
viewer = subprocess.Popen([sys.executable, "-m", "rerun", "--web-viewer", "--bind", "127.0.0.1",
                           "--port", str(args.grpc_port), "--web-viewer-port", str(args.web_port),
                           args.rrd], env=env, stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL, start_new_session=True)
url = (f"http://127.0.0.1:{args.web_port}/?url="
       + quote(f"rerun+http://127.0.0.1:{args.grpc_port}/proxy", safe=""))
try:
    time.sleep(4)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=[
            "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
            "--ignore-gpu-blocklist"])
        page = browser.new_page(viewport={"width": width, "height": height})
        page.goto(url)
        start = time.time()
        for i, wait in enumerate(waits):
            time.sleep(max(0.0, wait - (time.time() - start)))
            if args.click and i == len(waits) - 1:
                x, y = (float(v) for v in args.click.split(","))
                page.mouse.click(x, y)
                time.sleep(8)
            page.screenshot(path=args.out.replace(".png", f"_{i}.png"),
                            timeout=args.timeout * 1000)
        browser.close()
finally:
    os.killpg(viewer.pid, 15)
    viewer.wait(10)
