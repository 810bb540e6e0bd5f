"""Screenshots of the rerun web viewer on a recording, in headless Chromium.

    python scripts/viewer_screenshot.py run.rrd out.png 200     # -> out_0.png after 200 s

Needs Debian's ``chromium`` (apt-get install chromium) and ``playwright``
(pip install playwright) — neither is a dependency of bt-clutter. The viewer
(``rerun --web-viewer``) is bound to 127.0.0.1; the software rasterizer loads a
recording slowly: wait until the time cursor has reached the last tick.
Comma-separated waits give one screenshot each (``out_0.png``, ``out_1.png``).
"""
import os
import subprocess
import sys
import time

from playwright.sync_api import sync_playwright

rrd, out = sys.argv[1], sys.argv[2]
waits = [float(w) for w in sys.argv[3].split(",")]
click = sys.argv[4] if len(sys.argv) > 4 else ""  # "x,y": click there before the last shot
env = dict(os.environ, BROWSER="/bin/true")
viewer = subprocess.Popen([sys.executable, "-m", "rerun", "--web-viewer", "--bind", "127.0.0.1",
                           "--port", "9877", "--web-viewer-port", "9091", rrd], env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
try:
    time.sleep(4)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=[
            "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
            "--ignore-gpu-blocklist"])
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto("http://127.0.0.1:9091/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9877%2Fproxy")
        start = time.time()
        for i, w in enumerate(waits):
            time.sleep(max(0, w - (time.time() - start)))
            if click and i == len(waits) - 1:
                x, y = (float(v) for v in click.split(","))
                page.mouse.click(x, y)
                time.sleep(8)
            page.screenshot(path=out.replace(".png", f"_{i}.png"))
        browser.close()
finally:
    os.killpg(viewer.pid, 15)
    viewer.wait(10)
