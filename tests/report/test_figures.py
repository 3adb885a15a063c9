"""The report's figures: true-scale 3D, the Eq. 19 limit per pipe, one colour per pipe in HTML
and PNG, learning curves on a log scale without an empty success panel."""

from __future__ import annotations

import io

import numpy as np
import pytest
from matplotlib.image import imread

from fpro.manufacturing.feasible import eq11_ok, eq19_kappa_bounds
from fpro.manufacturing.params import BendLimits
from fpro.report import PipeReport
from fpro.report.figures import curvature_torsion_png, layout_png, learning_curves_png
from fpro.report.interactive import (
    layout_figure,
    learning_figure,
    profile_figure,
    true_scale_scene,
)
from fpro.report.model import Progress, profile_samples, success_target
from fpro.report.palette import OBSTACLE_COLOUR, pipe_colours, rgb
from fpro.report.profiles import grid_shape, profile

COLOURS = {"P-1": "#1f77b4", "P-2": "#d62728"}


@pytest.fixture(scope="module")
def pipes(path_a, path_c):
    return [PipeReport("P-1", path_a), PipeReport("P-2", path_c)]


def _ratios(scene_layout) -> tuple[np.ndarray, np.ndarray]:
    ratio = np.array([scene_layout.aspectratio[a] for a in "xyz"])
    span = np.array([np.ptp(scene_layout[f"{a}axis"].range) for a in "xyz"])
    return ratio, span


def test_layout_is_at_true_scale(scene, pipes):
    fig = layout_figure(pipes, COLOURS, scene)
    assert fig.layout.scene.aspectmode == "manual"
    ratio, span = _ratios(fig.layout.scene)
    lo, hi = scene.bounds
    np.testing.assert_allclose(span, hi - lo)
    np.testing.assert_allclose(ratio / ratio.max(), span / span.max(), rtol=1e-12)
    assert len(set(np.round(span, 6))) > 1  # a scene whose axes differ: the test can fail


def test_true_scale_scene_on_a_flat_box():
    layout = true_scale_scene(np.array([0.0, -50.0, 10.0]), np.array([400.0, 50.0, 30.0]))
    assert layout["aspectratio"] == {"x": 1.0, "y": 0.25, "z": 0.05}
    assert layout["zaxis"]["range"] == [10.0, 30.0]


def test_profile_panels_draw_the_eq19_limit_at_each_pipes_torsion(path_a):
    limits = BendLimits(R_min_mm=160.0)  # κ of path_a peaks at 0.007 > 1/160: some break it
    prof = profile(path_a, limits)
    smp = profile_samples(path_a)
    low, high = eq19_kappa_bounds(smp.tau, 160.0)
    np.testing.assert_array_equal(prof.kappa_high, high)
    np.testing.assert_array_equal(prof.kappa_low, low)
    assert prof.tau_max == pytest.approx(1 / 320)
    inside = (prof.kappa_low <= prof.kappa) & (prof.kappa <= prof.kappa_high)
    assert inside.any() and not inside.all()
    # inside the drawn range exactly where Eq. 11 holds (the same set)
    np.testing.assert_array_equal(inside | (smp.kappa == 0), eq11_ok(smp.kappa, smp.tau, 160.0))
    assert np.ptp(high) > 1e-4  # depends on τ(s): not the Eq. 20 box


def test_profile_figure_one_panel_per_pipe_with_the_limit(scene, path_a, path_c):
    pipes = [PipeReport(f"P-{i}", path_a if i % 2 else path_c) for i in range(1, 7)]
    colours = pipe_colours([p.name for p in pipes])
    limits = scene.manufacturing.limits
    fig = profile_figure(pipes, limits, colours)
    assert grid_shape(6) == (2, 4)
    assert [a.text for a in fig.layout.annotations] == [p.name for p in pipes]
    for pipe in pipes:
        traces = [t for t in fig.data if t.legendgroup == pipe.name]
        assert {t.name for t in traces} == {f"{pipe.name} κ", f"{pipe.name} τ",
                                           f"{pipe.name} nodes"}
        assert len({t.xaxis for t in traces}) == 1  # one panel each
    limit = [t for t in fig.data if t.legendgroup == "limit"]
    assert len(limit) == 2 * len(pipes) and limit[1].fill == "tonexty"
    np.testing.assert_allclose(np.asarray(limit[1].y, dtype=float),
                               profile(pipes[0].path, limits).kappa_high, rtol=1e-6)
    taus = sorted({round(s.y0, 9) for s in fig.layout.shapes})
    assert taus == [-0.005, 0.005]  # |τ| ≤ 1/(2 R_min), R_min = 100 mm


def _pixels_of(png: bytes, colour: str, tol: float = 2.5 / 255) -> int:
    image = imread(io.BytesIO(png))[..., :3]
    return int((np.abs(image - np.array(rgb(colour))) <= tol).all(axis=-1).sum())


def test_pipe_colours_are_the_same_in_html_and_png(scene, pipes):
    colours = pipe_colours(["P-2", "S-1"], list(scene.tasks))  # S-1 is a task of the scene
    assert colours == {"S-1": "#1f77b4", "P-2": "#2ca02c"}  # after S-1, S-2: the tasks first
    pipes = [PipeReport("P-2", pipes[1].path), PipeReport("S-1", pipes[0].path)]
    fig = profile_figure(pipes, scene.manufacturing.limits, colours)
    for pipe in pipes:
        lines = {t.line.color for t in fig.data if t.legendgroup == pipe.name and t.line.color}
        assert lines == {colours[pipe.name]}
    tubes = {t.name: t.color for t in layout_figure(pipes, colours, scene).data}
    assert {n: tubes[n] for n in colours} == colours
    png = curvature_torsion_png(pipes, scene.manufacturing.limits, colours)
    layout = layout_png(pipes, colours, scene)
    for name, colour in colours.items():
        assert _pixels_of(png, colour) > 100, name
        assert _pixels_of(layout, colour) > 50, name
    assert _pixels_of(png, "#ff7f0e") == 0  # S-2 is not drawn: its colour is not found


def _log(success: list[float]) -> Progress:
    steps = np.array([1e4, 2e4, 3e4])
    return Progress("p.csv", {"steps": steps, "mean_return": np.array([-9.0, -5.0, -2.0]),
                              "success_rate": np.array(success),
                              "best_l_align": np.array([20.0, 1.5, 0.2])})


def test_learning_curves_log_scale_and_target(pipes):
    fig = learning_figure(pipes, {"P-1": _log([0.0, 0.25, 0.5])}, COLOURS)
    titles = [a.text for a in fig.layout.annotations]
    assert titles == ["mean return (Fig. 9a)", "success rate", "best l_align (log scale)"]
    assert fig.layout.yaxis3.type == "log" and fig.layout.yaxis.type == "linear"
    (target,) = [t for t in fig.data if t.name.startswith("ε_final")]
    assert list(target.y) == [success_target()] * 2 == [0.05, 0.05]
    assert target.xaxis == "x3"


def test_success_panel_dropped_until_something_succeeds(pipes):
    fig = learning_figure(pipes, {"P-1": _log([0.0, 0.0, np.nan])}, COLOURS)
    assert [a.text for a in fig.layout.annotations] == ["mean return (Fig. 9a)",
                                                        "best l_align (log scale)"]
    assert not any(t.name == "P-1" and t.yaxis == "y3" for t in fig.data)
    two = imread(io.BytesIO(learning_curves_png(pipes, {"P-1": _log([0.0, 0.0, 0.0])},
                                                COLOURS)))
    three = imread(io.BytesIO(learning_curves_png(pipes, {"P-1": _log([0.0, 0.1, 0.0])},
                                                  COLOURS)))
    assert two.shape[1] / three.shape[1] == pytest.approx(2 / 3, abs=0.01)  # one panel fewer


def test_no_pipe_looks_like_an_obstacle():
    grey = np.array(rgb(OBSTACLE_COLOUR))
    for colour in pipe_colours([f"P{i}" for i in range(20)]).values():
        c = np.array(rgb(colour))
        assert np.ptp(c) > 0.12, colour  # has a hue (a grey has r = g = b)
        assert np.abs(c - grey).max() > 0.15, colour


def test_bench_draws_with_the_reports_pieces():
    from fpro.bench import figures as bench
    from fpro.report import figures, html, palette

    assert bench.png_bytes is figures.png_bytes and bench.render_layout is figures.render_layout
    assert bench.CSS is html.CSS and bench.LIMIT_STYLE is palette.LIMIT_STYLE
    copies = {"DPI", "OBSTACLE_RGBA", "_png", "_CSS", "PORT_RGBA"} & set(vars(bench))
    assert not copies, copies
