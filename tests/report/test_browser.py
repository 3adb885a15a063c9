"""The report in headless Chromium at 1400 x 1000: no wider than the window with every
<details> open, 3D at true scale, no console error. Runs only where Chromium is installed
(``/usr/bin/chromium``; ``make test`` does not install it)."""

from __future__ import annotations

import pytest
from matplotlib.image import imread

from fpro.report import PipeReport, write_report
from fpro.report.browser import CHROMIUM, WINDOW, check_page

pytestmark = pytest.mark.skipif(not CHROMIUM.is_file(), reason="needs /usr/bin/chromium")

#: Long values and many keys: the page must wrap them, not widen.
WIDE_METRICS = {"pl_mm": 280.0, "closed": True, "collision_free": True,
                "closure_message": "x" * 400,
                **{f"policy_metric_number_{i}": 1.0 / (i + 1) for i in range(30)}}


@pytest.fixture(scope="module")
def page_check(tmp_path_factory, scene, path_a, path_c, program_a):
    out = tmp_path_factory.mktemp("browser")
    pipes = [PipeReport(f"P-{i} with a long name", path_a if i % 2 else path_c,
                        program_a if i == 1 else None, WIDE_METRICS) for i in range(1, 9)]
    page = write_report(out / "run", pipes, scene)
    return check_page(page, out / "shot.png"), out / "shot.png"


def test_the_page_fits_the_window(page_check):
    check, _ = page_check
    assert check.inner_width == WINDOW[0]
    assert check.scroll_width <= WINDOW[0], check.scroll_width


def test_3d_view_at_true_scale_and_no_errors(page_check):
    check, _ = page_check
    assert check.webgl and check.plots == 3  # layout, profiles, one die program
    assert [s["id"] for s in check.scenes] == ["fpro-layout"]
    (scale,) = check.scale_errors()
    assert scale < 1e-6
    assert check.scenes[0]["aspectmode"] == "manual"
    assert check.errors == []


def test_screenshot_is_the_window(page_check):
    _, shot = page_check
    image = imread(shot)
    assert image.shape[:2] == (WINDOW[1], WINDOW[0])
    assert float(image[..., :3].std()) > 0.05  # drawn, not blank
