"""The validation report's HTML, opened in headless Chromium: no raw Markdown on the page, every
image loads, every video plays."""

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

from pepper_mj.policy import load
from pepper_mj.validate import validate

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
HARNESS = """<!doctype html><html><head><title>pending</title></head><body>
<iframe id="report" src="report.html" width="1200" height="900"></iframe>
<script>
const loaded = (media, event) => new Promise(done => {
  if (event === "load" ? media.complete : media.readyState >= 1) { done(); return; }
  media.addEventListener(event, done, {once: true});
  media.addEventListener("error", done, {once: true});
});
document.getElementById("report").onload = () => {
  const page = document.getElementById("report").contentDocument;
  const images = [...page.images], videos = [...page.querySelectorAll("video")];
  Promise.all([...images.map(i => loaded(i, "load")), ...videos.map(v => loaded(v, "loadedmetadata"))]).then(() => {
    const text = page.body.innerText;
    const raw = ["**", "](", "`"].filter(mark => text.includes(mark));
    document.title = [images.length, images.filter(i => i.naturalWidth > 0).length, videos.length,
                      videos.filter(v => v.duration > 0).length, raw.join(" ") || "none"].join(":");
  });
};
</script></body></html>
"""


def _open_in_chromium(folder: Path, page: str, profile: Path) -> str:
    """The title of ``page`` served from ``folder`` once headless Chromium has run its scripts."""
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(folder))
    handler.log_message = lambda *args: None  # type: ignore[method-assign]
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        proc = subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--autoplay-policy=no-user-gesture-required", f"--user-data-dir={profile}",
             "--virtual-time-budget=20000", "--dump-dom", f"http://127.0.0.1:{server.server_address[1]}/{page}"],
            capture_output=True, text=True, timeout=180,
        )
    finally:
        server.shutdown()
        server.server_close()
    title = re.search(r"<title>([^<]*)</title>", proc.stdout)
    assert title is not None, proc.stderr[-2000:]
    return title.group(1)


def test_the_report_shows_no_raw_markdown_and_its_images_and_videos_load(tmp_path: Path) -> None:
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("CI must have Debian's chromium (installed by .ci/run)")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    out = tmp_path / "validation"
    validate(load("builtin:scripted"), out, episodes_per_scenario=1, baselines=(), progress=False)
    html = (out / "report.html").read_text()
    assert html.count("<video") == 5 and "<strong>total</strong>" in html and "<code>builtin:scripted</code>" in html
    (out / "check.html").write_text(HARNESS)
    title = _open_in_chromium(out, "check.html", tmp_path / "profile")
    images, images_loaded, videos, videos_playing, raw = title.split(":")
    assert int(images) >= 1 and images_loaded == images, title
    assert int(videos) == 5 and videos_playing == videos, f"every video has a duration: {title}"
    assert raw == "none", f"raw Markdown on the page: {raw}"
