"""Check a report page in headless Chromium: its width, its 3D scales, its console errors,
and a screenshot.

Used by ``benchmarks/report_screenshot.py`` and by a test that runs where Chromium is
installed (Debian: ``apt-get install chromium``). The page is loaded twice from a private
copy: once with a probe script (opens every ``<details>``, then records the page's scroll
width, the console errors and each plotly scene's ranges and aspect ratio into the DOM,
which ``--dump-dom`` prints), once for the screenshot, as a reader first sees it. 3D
figures need WebGL: Chromium draws it in software (SwiftShader) when asked to.
"""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: Where Debian's package puts the browser.
CHROMIUM = Path("/usr/bin/chromium")
WINDOW = (1400, 1000)
#: Virtual time the page gets to load and draw, ms.
TIME_BUDGET_MS = 20_000
TIMEOUT_S = 180.0
#: No sandbox (runs as root in containers), no network, no profile left behind, WebGL in
#: software (``--enable-unsafe-swiftshader``: the automatic fallback is deprecated).
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--run-all-compositor-stages-before-draw")
_PROBE = """<script>
window.__fproErrors = [];
window.addEventListener("error", (e) => window.__fproErrors.push(String(e.message)));
(function () {
  const original = console.error;
  console.error = function (...args) { window.__fproErrors.push(args.join(" "));
                                       original.apply(console, args); };
})();
window.addEventListener("load", () => setTimeout(() => {
  document.querySelectorAll("details").forEach((d) => { d.open = true; });
  const scenes = [];
  document.querySelectorAll(".js-plotly-plot").forEach((div) => {
    const s = div._fullLayout && div._fullLayout.scene;
    if (s) scenes.push({id: div.id, aspectmode: s.aspectmode,
      aspectratio: [s.aspectratio.x, s.aspectratio.y, s.aspectratio.z],
      ranges: [s.xaxis.range, s.yaxis.range, s.zaxis.range],
      canvas: div.querySelectorAll("canvas").length});
  });
  const probe = document.createElement("pre");
  probe.id = "fpro-probe";
  probe.textContent = JSON.stringify({
    innerWidth: window.innerWidth,
    scrollWidth: Math.max(document.documentElement.scrollWidth, document.body.scrollWidth),
    scrollHeight: Math.max(document.documentElement.scrollHeight, document.body.scrollHeight),
    plots: document.querySelectorAll(".js-plotly-plot").length,
    webgl: !!document.createElement("canvas").getContext("webgl"),
    errors: window.__fproErrors, scenes: scenes});
  document.body.appendChild(probe);
}, 1000));
</script>"""
_PROBE_OUT = re.compile(r'<pre id="fpro-probe">(.*?)</pre>', re.DOTALL)


@dataclass(frozen=True)
class PageCheck:
    """What the browser measured (px; the height with every ``<details>`` open), the
    console errors and each 3D scene's ``{id, aspectmode, aspectratio, ranges}``."""

    inner_width: int
    scroll_width: int
    scroll_height: int
    plots: int
    webgl: bool
    errors: list[str] = field(default_factory=list)
    scenes: list[dict[str, Any]] = field(default_factory=list)

    @property
    def fits(self) -> bool:
        """The page is no wider than the window (no horizontal scrolling)."""
        return self.scroll_width <= self.inner_width

    def scale_errors(self) -> list[float]:
        """Per 3D scene, the largest relative difference between its aspect ratios and its
        axis ranges (0 at true scale)."""
        out = []
        for scene in self.scenes:
            span = [abs(hi - lo) for lo, hi in scene["ranges"]]
            ratio = scene["aspectratio"]
            k = max(span) / max(ratio)
            out.append(max(abs(r * k - s) / max(span) for r, s in zip(ratio, span, strict=True)))
        return out


def find_chromium() -> Path | None:
    """The Chromium binary, or None where none is installed."""
    if CHROMIUM.is_file():
        return CHROMIUM
    found = shutil.which("chromium") or shutil.which("chromium-browser")
    return Path(found) if found else None


def _run(chromium: Path, args: list[str], profile: Path) -> str:
    cmd = [str(chromium), *FLAGS, f"--user-data-dir={profile}", *args]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"chromium failed ({done.returncode}): {done.stderr[-2000:]}")
    return done.stdout


def check_page(page: str | Path, screenshot: str | Path | None = None,
               window: tuple[int, int] = WINDOW, chromium: Path | None = None) -> PageCheck:
    """Load ``page`` (an HTML file) at ``window`` (width, height) and measure it; write a
    PNG of the window to ``screenshot`` when given. RuntimeError without a browser."""
    chromium = chromium or find_chromium()
    if chromium is None:
        raise RuntimeError("no chromium found (Debian: apt-get install chromium)")
    page = Path(page)
    size = f"--window-size={window[0]},{window[1]}"
    budget = f"--virtual-time-budget={TIME_BUDGET_MS}"
    with tempfile.TemporaryDirectory(prefix="fpro-chromium-") as tmp:
        tmp_dir = Path(tmp)
        probed = tmp_dir / page.name
        text = page.read_text(encoding="utf-8")
        head = text.lower().find("<head>")
        at = head + len("<head>") if head >= 0 else 0
        probed.write_text(text[:at] + _PROBE + text[at:], encoding="utf-8")
        for name in (p.name for p in page.parent.glob("*.png")):  # images the page links
            shutil.copy(page.parent / name, tmp_dir / name)
        dom = _run(chromium, [size, budget, "--dump-dom", probed.as_uri()], tmp_dir / "p1")
        if screenshot is not None:
            shot = Path(screenshot).resolve()
            shot.parent.mkdir(parents=True, exist_ok=True)
            _run(chromium, [size, budget, f"--screenshot={shot}", page.resolve().as_uri()],
                 tmp_dir / "p2")
    found = _PROBE_OUT.search(dom)
    if found is None:
        raise RuntimeError("the page never finished loading (no probe output in the DOM)")
    data = json.loads(html.unescape(found.group(1)))
    return PageCheck(int(data["innerWidth"]), int(data["scrollWidth"]),
                     int(data["scrollHeight"]), int(data["plots"]), bool(data["webgl"]),
                     list(data["errors"]), list(data["scenes"]))
