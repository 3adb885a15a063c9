"""Route pipes of a scene, close them on their ports, write their files and the report.

The flow behind ``fpro route`` and ``fpro demo``, callable from a notebook::

    run = route_all("aeroengine", None, None, Path("out/route"), log=print)
    print(run.summary())

Each pipe goes through :func:`fpro.route.route_pipe` (several pipes with ``layout``
through :func:`fpro.layout.route_layout`, clear of each other: docs/layout.md), then
:func:`fpro.route.write_pipe`, and all of them into one ``report.html``
(:func:`fpro.report.write_report`). Progress lines and warnings go to ``log``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fpro.errors import FproError, InputError
from fpro.route import DEFAULT_SAMPLES

#: The delivered pipes' centre lines as one STEP file (B-splines, docs/export.md).
LAYOUT_STEP = "layout.step"
if TYPE_CHECKING:
    from fpro.layout import LayoutResult
    from fpro.report import PairGap
    from fpro.route import RoutedPipe


@dataclass(frozen=True)
class RouteRun:
    """What :func:`route_all` routed and wrote into ``out``."""

    out: Path
    routed: list[RoutedPipe]
    unrouted: list[str]  #: pipes of a layout that got no route
    layout_text: str  #: the pairwise gap table (and the layout's files); "" for one pipe
    report: Path  #: report.html

    @property
    def not_delivered(self) -> list[str]:
        """Pipes not closed on their port or not collision-free (or not routed at all)."""
        from fpro.layout import is_delivered

        return self.unrouted + [r.name for r in self.routed if not is_delivered(r)]

    def summary(self) -> str:
        """The metrics table, the layout's gaps and what was written, as printed by the CLI."""
        from fpro.route import metrics_table

        closed = sum(r.closure.closed for r in self.routed)
        lines = [metrics_table(self.routed)]
        if self.layout_text:
            lines.append(self.layout_text)
        lines.append(f"\n{closed}/{len(self.routed)} pipes closed on their ports. Wrote "
                     f"{self.out}/<pipe>/{{path.json, program.csv, program.json, program.png, "
                     f"pipe.stl, metrics.json}} and {self.report}")  # fmt: skip
        if (self.out / LAYOUT_STEP).is_file():
            lines.append(f"Wrote {self.out / LAYOUT_STEP} (the delivered centre lines as STEP)")
        return "\n".join(lines)


def route_all(scene_name: str, pipes: Sequence[str] | None, policy: Path | None, out: Path,
              title: str = "fpro route", *, samples: int = DEFAULT_SAMPLES, seed: int = 0,
              method: str = "auto", force: bool = False, layout: bool = False,
              log: Callable[[str], None] = print) -> RouteRun:  # fmt: skip
    """Route ``pipes`` of the scene (None: every task) with ``method`` (``fpro.route.METHODS``)
    and write ``out``; with ``layout``, several pipes are routed together. Nothing is routed
    or written when a pipe, the method or a policy is wrong (InputError, FproError)."""
    from fpro.report import PipeReport, write_report
    from fpro.route import METHODS, find_policy, policy_mismatch, route_pipe, write_pipe
    from fpro.scene import load_field, load_scene
    from fpro.scene.ports import task_port_problems

    if method not in METHODS:
        raise InputError(f"choose one of {', '.join(METHODS)}", field="--method", value=method)
    scene = load_scene(scene_name)
    names = list(scene.tasks) if pipes is None else list(pipes)
    for name in names:
        if name not in scene.tasks:
            raise InputError(f"is not a task of scene {scene.name!r} "
                             f"(tasks: {', '.join(scene.tasks)})", field="--pipe", value=name)
    files = {name: None if method == "search" else
             find_policy(policy, scene.name, name, required=method == "policy")
             for name in names}  # fmt: skip
    for name, file in files.items():  # before anything is routed or written
        mismatch = None if file is None else policy_mismatch(_identity(file), scene, name, file)
        if mismatch is not None and not force:
            raise FproError(mismatch)
        if mismatch is not None:
            log(f"warning: {mismatch.split(': train one')[0]} (--force)")
    field = load_field(scene)
    for name in names:
        for problem in task_port_problems(field, scene.tasks[name]):
            log(f"warning: {name}: {problem}; no pipe can leave it collision-free")
    options = {"samples": samples, "seed": seed, "force_policy": force}
    routed, unrouted, result = [], [], None
    if layout and len(names) > 1:
        from fpro.layout import route_layout

        result = route_layout(scene, names, field, policy_files=files, method=method, log=log,
                              **options)  # fmt: skip
        routed = [r for n in names if (r := result.routed.get(n)) is not None]
        unrouted = [n for n in names if result.routed.get(n) is None]
    for name in [] if result is not None else names:
        log(f"routing {name} ...")
        routed.append(route_pipe(scene, name, files[name], field, method=method, **options))
    written = [path for item in routed for path in write_pipe(out, item).values()]
    layout_text, gaps = "", []
    if result is not None:
        layout_text, layout_files, gaps = _write_layout(out, result)
        written += layout_files
    elif len(routed) > 1:
        layout_text, gaps = _independent_gaps(scene, routed)
    step = _write_step(out, routed, log)
    if step is not None:
        written.insert(0, step)
    reports = [
        PipeReport(r.name, r.path, r.program, r.metrics(),
                   None if files[r.name] is None else _progress_log(files[r.name]))
        for r in routed
    ]
    downloads = [f.relative_to(out).as_posix() for f in written
                 if f.is_file() and f.suffix != ".png"]  # the figures are linked below
    html = write_report(out, reports, scene, title=f"{title}: {scene.name}",
                        downloads=downloads, gaps=gaps)  # fmt: skip
    return RouteRun(out, routed, unrouted, layout_text, html)


def _write_step(out: Path, routed: Sequence[RoutedPipe], log: Callable[[str], None]) -> Path | None:
    """Write the delivered pipes' centre lines as one STEP (``layout.step``,
    docs/export.md); None, with a note in ``log``, without the CAD extra or a delivered
    pipe (and a ``layout.step`` of an earlier run into ``out`` is removed: it would not
    be this run's)."""
    from fpro.cad import occ
    from fpro.cad.export import export
    from fpro.layout import is_delivered

    (out / LAYOUT_STEP).unlink(missing_ok=True)
    delivered = [r.path for r in routed if is_delivered(r)]
    if not delivered:
        return None
    try:
        occ.require()
        export(delivered, "step", out / LAYOUT_STEP)
    except FproError as exc:
        log(f"note: {LAYOUT_STEP} not written: {exc}")
        return None
    return out / LAYOUT_STEP


def _write_layout(out: Path, result: LayoutResult
                  ) -> tuple[str, list[Path], list[PairGap]]:  # fmt: skip
    """Write ``layout.json`` and ``layout.stl``; the pairwise gap table to print, the files
    and the gaps for the report."""
    from fpro.layout import gap_report, gap_table, write_layout

    gaps, required = gap_report(result.paths(), result.clearances)
    pairs = _pair_gaps(gaps, required)
    files = write_layout(out, result, gaps, required)
    lines = [f"\npairwise surface gaps (mm, exact tube geometry), layout order "
             f"{', '.join(result.order)}, re-routed: {', '.join(result.rerouted) or 'none'}",
             gap_table(gaps, required)]  # fmt: skip
    for name, failure in result.failures.items():
        blocked = failure["blocked_by"]
        cause = (f"blocked by {', '.join(blocked)}" if blocked
                 else "not caused by the other pipes (not delivered alone either)")
        lines.append(f"{name}: {failure['message']}; {cause}")
    lines.append(f"Wrote {files['json']} and {files['stl']}")
    return "\n".join(lines), [files["json"], files["stl"]], pairs


def _independent_gaps(scene: Any, routed: Sequence[RoutedPipe]) -> tuple[str, list[PairGap]]:
    """The pairwise gap table of pipes routed each on its own (blind to one another), to
    print, and its pairs for the report: whether they clear each other is then measured,
    not arranged."""
    from fpro.layout import gap_report, gap_table, pipe_clearances

    gaps, required = gap_report({r.name: r.path for r in routed}, pipe_clearances(scene))
    text = (f"\npairwise surface gaps (mm, exact tube geometry) of the pipes routed each on "
            f"its own (--independent: not arranged to clear each other)\n"
            f"{gap_table(gaps, required)}")  # fmt: skip
    return text, _pair_gaps(gaps, required)


def _pair_gaps(gaps: dict[tuple[str, str], float], required: dict[tuple[str, str], float]
               ) -> list[PairGap]:  # fmt: skip
    """The report's rows of measured against required gaps."""
    from fpro.report import PairGap

    return [PairGap(a, b, gap, required[(a, b)]) for (a, b), gap in gaps.items()]


def _identity(policy_file: Path) -> dict:
    """What a policy file says it was trained for (``Policy.identity``)."""
    from fpro.agents import load_policy

    return load_policy(policy_file).identity


def _progress_log(policy_file: Path) -> Path | None:
    """The training log beside a policy (``progress.csv`` or ``<pipe>.progress.csv``)."""
    for candidate in (policy_file.parent / "progress.csv",
                      policy_file.with_suffix(".progress.csv")):
        if candidate.is_file():
            return candidate
    return None
