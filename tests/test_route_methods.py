"""Routing without a policy: the fitted search route, closed and shortened (``--method``)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml

from fpro.cli import main
from fpro.errors import FproError
from fpro.geometry.path import PipePath
from fpro.manufacturing.feasible import eq11_ok
from fpro.refine.verify import angle_deg
from fpro.route import route_pipe
from fpro.scene import load_field, load_scene, scene_from_dict
from fpro.search import route_search

pytestmark = pytest.mark.slow

#: A box with a block in the inner corner of an L-shaped task: one left turn around it
#: (the straight diagonal and a tight turn both collide).
CORNER = {
    "name": "corner",
    "bounds": {"min": [0, 0, 0], "max": [500, 500, 300]},
    "resolution": 10,
    "obstacles": [{"type": "box", "name": "block", "position": [200, 300, 150],
                   "size": [220, 220, 300]}],
    "ports": [
        {"name": "A", "position": [40, 90, 150], "direction": [1, 0, 0]},
        {"name": "G", "position": [380, 460, 150], "direction": [0, -1, 0]},
    ],
    "pipes": [{"name": "L", "start": "A", "target": "G", "diameter": 16}],
}


@pytest.fixture(scope="module")
def corner(tmp_path_factory):
    scene = scene_from_dict(CORNER, file="corner.yaml")
    return scene, load_field(scene, cache_dir=tmp_path_factory.mktemp("field"))


@pytest.fixture(scope="module")
def simple():
    scene = load_scene("simple")
    return scene, load_field(scene)


def test_auto_without_a_policy_delivers_a_closed_collision_free_pipe(corner):
    scene, field = corner
    pipe = "L"
    routed = route_pipe(scene, pipe, None, field, method="auto")
    m = routed.metrics()
    task = scene.tasks[pipe]
    assert m["closed"] and m["collision_free"] and m["policy_seed"].startswith("search")
    # collision-free on the exact geometry (the box), not only on the collision field
    assert m["exact_min_clearance_mm"] >= 0.0
    assert scene.exact_distance(routed.path.sample(0.5).xyz).min() >= scene.tasks[pipe].radius
    # the claims hold on the delivered pipe itself: ports, clearance, Eq. 19
    samples = routed.path.sample(0.5)
    assert np.linalg.norm(samples.xyz[-1] - task.target.position) <= 0.5
    assert angle_deg(samples.tangent[-1], -np.asarray(task.target.direction)) <= 0.5
    assert np.asarray(field.distance(samples.xyz)).min() >= task.radius
    assert eq11_ok(samples.kappa, samples.tau, scene.manufacturing.limits.R_min_mm).all()
    assert routed.program is not None and m["program_error"] is None
    assert routed.program.manufacturable
    # shortening never lengthens the closed pipe
    assert m["pl_mm"] <= m["policy_closed_pl_mm"] + 1e-9


def _without_reversal(scene):
    """``scene`` with bend reversal off: simple/S-1's S-bend then needs a twisted plane."""
    data = scene.spec.model_dump(mode="json")
    data.setdefault("manufacturing", {})["bend_reversal"] = False
    return data


def test_a_pipe_that_does_not_close_is_never_claimed_closed(simple):
    # without bend reversal simple/S-1 (an S-bend past the block) does not close from the
    # fitted search seed (docs/routing.md): whatever comes back, its claim matches the pipe
    scene = scene_from_dict(_without_reversal(simple[0]), file="simple-no-reversal.yaml")
    field = load_field(scene)
    routed = route_pipe(scene, "S-1", None, field, method="search")
    m = routed.metrics()
    samples = routed.path.sample(0.5)
    clear = np.asarray(field.distance(samples.xyz)).min() >= scene.tasks["S-1"].radius
    assert m["collision_free"] == clear
    assert not m["closed"] or clear


@pytest.mark.slow
def test_auto_with_no_policy_routes_the_simple_scene(simple):
    # S-1 is an S-bend past the block: the die passes through its centre and the second
    # bend reverses (kappa < 0); S-2 arches over the block, R_min above its ports
    scene, field = simple
    for pipe in scene.tasks:
        routed = route_pipe(scene, pipe, None, field, method="auto")
        m = routed.metrics()
        assert m["closed"] and m["collision_free"] and routed.program is not None, pipe
        assert m["exact_min_clearance_mm"] >= 0.0
        samples = routed.path.sample(0.5)
        assert np.asarray(field.distance(samples.xyz)).min() >= scene.tasks[pipe].radius
        assert eq11_ok(samples.kappa, samples.tau, 100.0).all()
        if pipe == "S-1":
            assert routed.path.nodes_kappa.min() < 0.0


def test_policy_method_needs_a_policy(simple):
    scene, field = simple
    with pytest.raises(FproError, match="needs a policy"):
        route_pipe(scene, "S-1", None, field, method="policy")


def _run(capsys, *argv: str) -> tuple[int, str]:
    with pytest.raises(SystemExit) as done:
        main(list(argv))
    out = capsys.readouterr()
    return int(done.value.code or 0), out.out + out.err


def test_cli_route_search_and_path_fit(tmp_path, corner, capsys):
    scene, field = corner
    yaml_file = tmp_path / "corner.yaml"
    import yaml

    yaml_file.write_text(yaml.safe_dump(CORNER), encoding="utf-8")
    code, output = _run(capsys, "route", "--scene", str(yaml_file), "--pipe", "L",
                        "--method", "search", "--out", str(tmp_path / "r"))  # fmt: skip
    assert code == 0, output
    assert "1/1 pipes closed" in output
    delivered = PipePath.load(tmp_path / "r" / "L" / "path.json")
    # fit the search route's centre line given as CSV in fpro's own columns (s first)
    line = route_search(scene, "L", field=field).centreline.xyz
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))])
    csv = tmp_path / "line.csv"
    csv.write_text("s_mm,x_mm,y_mm,z_mm\n" + "\n".join(
        ",".join(f"{v:.4f}" for v in (si, *p)) for si, p in zip(s, line, strict=True)))
    out = tmp_path / "fit.json"
    code, output = _run(capsys, "path", "fit", str(csv), "--scene", str(yaml_file), "--pipe",
                        "L", "--out", str(out))  # fmt: skip
    assert code == 0, output
    assert "max distance" in output and out.is_file()
    assert PipePath.load(out).length == pytest.approx(delivered.length, rel=0.5)


def test_route_exits_1_and_names_a_pipe_that_was_not_delivered(tmp_path, capsys, simple):
    # without bend reversal simple/S-1 does not close from the fitted search seed
    # (docs/routing.md); its files are written all the same
    scene_file = tmp_path / "simple-no-reversal.yaml"
    scene_file.write_text(yaml.safe_dump(_without_reversal(simple[0])))
    code, output = _run(capsys, "route", "--scene", str(scene_file), "--pipe", "S-1",
                        "--method", "search", "--out", str(tmp_path / "r"))  # fmt: skip
    assert code == 1, output
    assert "not delivered" in output and "S-1" in output
    assert (tmp_path / "r" / "S-1" / "metrics.json").is_file()


def _unclosed(seeds):
    """The search seeds as if none had closed on its port."""
    return [dataclasses.replace(s, closure=dataclasses.replace(s.closure, closed=False))
            for s in seeds]  # fmt: skip


def test_when_no_search_seed_closes_the_free_space_seed_is_closed(corner, monkeypatch):
    import fpro.route
    from fpro.search import closed_search_seeds

    scene, field = corner
    monkeypatch.setattr(fpro.route, "closed_search_seeds",
                        lambda *args: _unclosed(closed_search_seeds(*args)))  # fmt: skip
    routed = route_pipe(scene, "L", None, field, method="search")
    tried = {s["seed"]: s["closed"] for s in routed.metrics()["policy_seeds_tried"]}
    assert tried["free-space"] and not tried["search"]
    assert routed.metrics()["policy_seed"] == "free-space"
    assert routed.closure.closed and routed.metrics()["collision_free"]
    assert routed.metrics()["policy_search_pl_mm"] > 0  # the report's reference length


def _closures_failing_first(monkeypatch, fails: int) -> list[bool]:
    """``fpro.refine.close_task`` with its first ``fails`` results marked not closed; the
    list records what each call returned."""
    import fpro.refine

    real, calls = fpro.refine.close_task, []

    def close_task(*args, **kwargs):
        result = real(*args, **kwargs)
        if len(calls) < fails:
            result = dataclasses.replace(result, closed=False)
        calls.append(result.closed)
        return result

    monkeypatch.setattr(fpro.refine, "close_task", close_task)
    return calls


def test_the_free_space_seed_tries_the_next_start_where_the_shortest_does_not_close(
        corner, monkeypatch):  # fmt: skip
    from fpro.refine import ClosureConfig
    from fpro.search import free_space_seed

    scene, field = corner
    calls = _closures_failing_first(monkeypatch, fails=2)
    seed = free_space_seed(scene, "L", field, ClosureConfig())
    assert seed is not None and seed.closure.closed
    # the shortest start as shortened and as closed failed, the next start closed
    assert calls[:2] == [False, False] and calls[-1] and len(calls) == 3
    assert seed.seed["free_space_rank"] == 1 and seed.seed["free_space_form"] == "shortened"
    assert seed.seed["free_space_tries"] == 3


def test_a_free_space_seed_that_never_closes_is_the_nearest_miss(corner, monkeypatch):
    from fpro.refine import ClosureConfig
    from fpro.search import free_space_seed

    scene, field = corner
    calls = _closures_failing_first(monkeypatch, fails=10**6)
    seed = free_space_seed(scene, "L", field, ClosureConfig())
    assert seed is not None and not seed.closure.closed
    assert seed.seed["free_space_tries"] == len(calls) and len(calls) % 2 == 0 and calls


def test_a_lattice_without_a_route_leaves_the_free_space_seed(corner, monkeypatch):
    import fpro.route

    def no_route(*args):
        raise FproError("L: no free 10 mm lattice node next to the start stub")

    scene, field = corner
    monkeypatch.setattr(fpro.route, "closed_search_seeds", no_route)
    routed = route_pipe(scene, "L", None, field, method="search")
    assert routed.metrics()["policy_seed"] == "free-space" and routed.closure.closed
    assert "no free 10 mm lattice node" in routed.metrics()["policy_seed_failures"][0]


def test_a_closed_search_seed_is_not_joined_by_the_free_space_seed(corner):
    scene, field = corner
    routed = route_pipe(scene, "L", None, field, method="search")
    assert routed.closure.closed
    assert "free-space" not in {s["seed"] for s in routed.metrics()["policy_seeds_tried"]}


def test_a_wide_corridor_search_keeps_its_distance(corner):
    from fpro.search import SearchConfig, route_search_all

    scene, field = corner
    radius = scene.tasks["L"].radius
    plain = route_search_all(scene, "L", field=field)["length"]
    wide = route_search_all(scene, "L", SearchConfig(widen_mm=30.0), field=field)["length"]
    assert field.distance(plain.centreline.xyz).min() < radius + 30.0 - 5.0  # hugs the block
    # the stubs leave the ports at their own distance; the rest keeps the corridor's
    inner = wide.centreline.xyz[wide.centreline.s > 200.0]
    assert field.distance(inner).min() >= radius + 30.0 - 1.0


def test_when_nothing_else_closes_a_wide_corridor_seed_is_closed(corner, monkeypatch):
    import fpro.route
    from fpro.search import closed_search_seeds

    def narrow_fails(*args, **kwargs):
        seeds = closed_search_seeds(*args, **kwargs)
        return seeds if kwargs.get("widen_mm", 0.0) > 0.0 else _unclosed(seeds)

    scene, field = corner
    monkeypatch.setattr(fpro.route, "closed_search_seeds", narrow_fails)
    monkeypatch.setattr(fpro.route, "free_space_seed", lambda *args: None)
    routed = route_pipe(scene, "L", None, field, method="search")
    tried = {s["seed"]: s["closed"] for s in routed.metrics()["policy_seeds_tried"]}
    assert not tried["search"] and tried["search-wide"]
    assert routed.metrics()["policy_seed"] == "search-wide"
    assert routed.closure.closed and routed.metrics()["collision_free"]
    plain = closed_search_seeds(scene, "L", field, None)[0].seed["search_pl_mm"]
    assert routed.metrics()["policy_search_pl_mm"] == plain  # the ordinary reference


def test_the_reference_route_falls_back_to_a_wide_corridor(corner, monkeypatch):
    import fpro.search.seeds as seeds_module
    from fpro.search import closed_search_seeds, reference_route

    def narrow_fails(*args, **kwargs):
        seeds = closed_search_seeds(*args, **kwargs)
        return seeds if kwargs.get("widen_mm", 0.0) > 0.0 else _unclosed(seeds)

    scene, field = corner
    monkeypatch.setattr(seeds_module, "closed_search_seeds", narrow_fails)
    path = reference_route(scene, "L", field)  # the guide route of training, too
    radius = scene.tasks["L"].radius
    assert field.distance(path.sample(1.0).xyz).min() >= radius


def test_without_a_closed_search_pipe_the_guide_is_the_closed_free_space_pipe(corner,
                                                                              monkeypatch):
    import fpro.search
    from fpro.agents.envs import guide_route

    tried = []

    def nothing_closes(scene, pipe, field, config, fitted=None):
        tried.append(config.min_lead_out_mm)
        raise FproError(f"{pipe}: no search route closed on the port")

    scene, field = corner
    monkeypatch.setattr(fpro.search, "reference_route", nothing_closes)
    guide = guide_route(scene, "L")
    task = scene.tasks["L"]
    assert len(tried) == 2  # the guide's 40 mm lead-out, then the closure's own
    assert np.linalg.norm(guide[0] - task.start.position) <= 0.01
    assert np.linalg.norm(guide[-1] - task.target.position) <= 0.5
    assert np.asarray(field.distance(guide)).min() >= task.radius


def test_a_second_closure_setting_closes_the_same_fitted_searches(corner, monkeypatch):
    import fpro.search.seeds as seeds
    from fpro.refine import ClosureConfig
    from fpro.search import reference_route

    calls = []
    real = seeds.fitted_search_seeds

    def counted(*args, **kwargs):
        calls.append(kwargs.get("widen_mm", 0.0))
        return real(*args, **kwargs)

    scene, field = corner
    monkeypatch.setattr(seeds, "fitted_search_seeds", counted)
    fitted: dict = {}
    long_lead = reference_route(scene, "L", field, ClosureConfig(min_lead_out_mm=40.0), fitted)
    assert calls == [0.0] and set(fitted) == {0.0}
    plain = reference_route(scene, "L", field, ClosureConfig(), fitted)
    assert calls == [0.0]  # the search and the fit are not repeated
    assert plain.length == pytest.approx(reference_route(scene, "L", field).length, abs=1e-9)
    assert long_lead.length > 0


def test_a_miss_on_the_port_but_through_an_obstacle_ranks_after_a_clear_near_miss():
    from types import SimpleNamespace

    from fpro.search import ClosedSeed

    def seed(position_mm, angle_deg, clearance_mm, closed=False):
        closure = SimpleNamespace(closed=closed, end_position_error_mm=position_mm,
                                  end_angle_error_deg=angle_deg,
                                  min_clearance_mm=clearance_mm,
                                  path=SimpleNamespace(length=900.0))  # fmt: skip
        return ClosedSeed(closure, {})

    through = seed(0.0, 0.0, -265.0)  # on the port, 265 mm into the casing
    near = seed(0.32, 0.9, 0.28)  # clear, 0.9 deg off the port
    closed = seed(0.0, 0.0, 0.5, closed=True)
    assert sorted([through, near, closed], key=ClosedSeed.key) == [closed, near, through]
    assert near.key() == (True, pytest.approx(1.22))
