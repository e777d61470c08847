"""The validation report's HTML, opened in headless Chromium: every image loads."""

from __future__ import annotations

import functools
import http.server
import os
import re
import shutil
import subprocess
import threading
from pathlib import Path

import pytest

from pepper_mj.validate import validate

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
HARNESS = """<!doctype html><html><head><title>pending</title></head><body>
<iframe id="report" src="report.html" width="1200" height="900"></iframe>
<script>
document.getElementById("report").onload = () => {
  const images = [...document.getElementById("report").contentDocument.images];
  Promise.all(images.map(i => i.complete ? null : new Promise(done => { i.onload = i.onerror = done; })))
    .then(() => { document.title = images.length + ":" + images.filter(i => i.naturalWidth > 0).length; });
};
</script></body></html>
"""


def test_the_report_opens_in_headless_chromium_with_every_image_loaded(tmp_path: Path) -> None:
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("CI must have Debian's chromium (installed by .ci/run)")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    out = tmp_path / "validation"
    validate("builtin:scripted", out, episodes_per_scenario=1, baselines=(), progress=False)
    (out / "check.html").write_text(HARNESS)
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(out))
    handler.log_message = lambda *args: None  # type: ignore[method-assign]
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        proc = subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=10000", "--dump-dom",
             f"http://127.0.0.1:{server.server_address[1]}/check.html"],
            capture_output=True, text=True, timeout=120,
        )
    finally:
        server.shutdown()
        server.server_close()
    title = re.search(r"<title>([^<]*)</title>", proc.stdout)
    assert title is not None, proc.stderr[-2000:]
    total, loaded = (int(n) for n in title.group(1).split(":"))
    assert total >= 1 and loaded == total
