"""The shared bench store: claims, two runners on one store, --seed, collect, install."""

from __future__ import annotations

import csv
import json
import os
import socket
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from fpro.bench.claims import claim_file, held, read_claim, release, try_claim
from fpro.bench.collect import collect
from fpro.bench.runner import BenchSpec, run_bench
from fpro.bench.store import RESULT_FILE, install_run, pack_folder, run_dir
from fpro.cli import main
from fpro.errors import FproError

#: A registered stand-in method: records each call in LOG (one line, O_APPEND) and
#: returns a deterministic result; the runner treats it like any method.
FAKE = textwrap.dedent('''
    import os, sys, time
    from pathlib import Path
    import numpy as np
    from fpro.methods.registry import METHODS, MethodResult

    def fake(scene, pipe, seed, steps, out_dir):
        with open(os.environ["FAKE_LOG"], "a") as log:
            log.write(f"{pipe} {seed} {os.getpid()}\\n")
        time.sleep(float(os.environ.get("FAKE_SLEEP", "0")))
        xyz = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
        return MethodResult(method="fake", pipe=pipe, seed=seed, steps=steps, wall_s=0.0,
            path=None, xyz=xyz, s=np.array([0.0, 1.0]), kappa=np.zeros(2), tau=np.zeros(2),
            metrics={"pl_mm": 100.0 + seed, "cfi": True, "mvr_percent": 0.0, "l_align": 0.0,
                     "end_position_error_mm": 0.0, "end_angle_error_deg": 0.0,
                     "success": True},
            refined=None, progress_csv=None)

    METHODS["fake"] = fake
''')


def _runner_script(out: Path, seeds: int) -> str:
    return FAKE + textwrap.dedent(f'''
        from fpro.bench.runner import BenchSpec, run_bench
        spec = BenchSpec(scene="simple", out=Path({str(out)!r}), methods=("fake",),
                         seeds={seeds}, steps=1)
        o = run_bench(spec, progress=False, notify=lambda line: None)
        print(len(o.ran), len(o.skipped), len(o.claimed))
    ''')


def test_a_claim_is_exclusive_and_released(tmp_path):
    folder = tmp_path / "runs" / "m" / "p" / "seed0"
    first = try_claim(folder)
    assert first is not None and try_claim(folder) is None
    holder = read_claim(claim_file(folder))
    assert holder["pid"] == os.getpid() and holder["host"] == socket.gethostname()
    release(first)
    assert not claim_file(folder).exists()
    assert try_claim(folder) is not None


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_a_stale_local_claim_is_taken_over_a_remote_one_is_not(tmp_path):
    folder = tmp_path / "seed0"
    claim_file(folder).write_text(json.dumps(
        {"host": socket.gethostname(), "pid": _dead_pid(), "time": 0.0, "token": "old"}))
    taken = try_claim(folder)
    assert taken is not None and read_claim(taken.file)["token"] == taken.token
    other = tmp_path / "seed1"
    claim_file(other).write_text(json.dumps(
        {"host": "another-host", "pid": _dead_pid(), "time": 0.0, "token": "x"}))
    assert try_claim(other) is None
    claim_file(tmp_path / "seed2").write_text("")  # being written: held, not stale
    assert try_claim(tmp_path / "seed2") is None


def test_racing_processes_win_each_claim_once_also_over_stale_ones(tmp_path):
    n = 40
    dead = _dead_pid()
    for k in range(0, n, 2):  # every other run has a stale claim of a dead local process
        claim_file(tmp_path / f"seed{k}").write_text(json.dumps(
            {"host": socket.gethostname(), "pid": dead, "time": 0.0, "token": f"t{k}"}))
    # each process holds its claims until every one has finished claiming: a claimant that
    # exited is dead, and its claims are stale and rightly taken over
    script = textwrap.dedent(f'''
        import sys
        from pathlib import Path
        from fpro.bench.claims import try_claim
        won = [k for k in range({n}) if try_claim(Path({str(tmp_path)!r}) / f"seed{{k}}")]
        print(" ".join(map(str, won)), flush=True)
        sys.stdin.read()
    ''')
    procs = [subprocess.Popen([sys.executable, "-c", script], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True) for _ in range(4)]  # fmt: skip
    lines = [p.stdout.readline() for p in procs]
    for p in procs:
        p.communicate("")
    won = [int(k) for line in lines for k in line.split()]
    assert all(p.returncode == 0 for p in procs)
    assert sorted(won) == list(range(n))  # every run claimed, none twice


@pytest.mark.slow
def test_two_runners_on_one_store_never_run_a_job_twice(tmp_path):
    log = tmp_path / "calls.log"
    env = {**os.environ, "FAKE_LOG": str(log), "FAKE_SLEEP": "0.5", "NUMBA_NUM_THREADS": "1"}
    store = tmp_path / "store"
    procs = [subprocess.Popen([sys.executable, "-c", _runner_script(store, 5)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]  # fmt: skip
    outs = [p.communicate() for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    calls = [tuple(line.split()[:2]) for line in log.read_text().splitlines()]
    expected = {(p, str(k)) for p in ("S-1", "S-2") for k in range(5)}
    assert sorted(calls) == sorted(expected)  # each of the 10 jobs ran exactly once
    assert len({line.split()[2] for line in log.read_text().splitlines()}) == 2  # shared
    ran = [int(out.split()[0]) for out, _ in outs]
    assert sum(ran) == 10
    with open(store / "results.csv", newline="") as handle:  # the last writer saw all
        rows = list(csv.DictReader(handle))
    assert sorted((r["pipe"], r["seed"]) for r in rows) == sorted(expected)


def _rows(store: Path) -> list[dict[str, str]]:
    with open(store / "results.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    for r in rows:  # wall times differ between runs of the same job
        r.pop("wall_s")
        r.pop("refine_wall_s")
    return rows


def _search(out: Path, **kw: object) -> BenchSpec:
    return BenchSpec(scene="simple", out=out, methods=("search",), steps=1, **kw)  # type: ignore[arg-type]


@pytest.mark.slow
def test_seed_selector_and_collect_of_partial_stores_equals_the_full_run(tmp_path):
    full = run_bench(_search(tmp_path / "full", seeds=3), progress=False, notify=print)
    assert len(full.ran) == 6
    a = run_bench(_search(tmp_path / "a", seed_list=(0, 2)), progress=False, notify=print)
    assert sorted(k for _, _, k in a.ran) == [0, 0, 2, 2]
    b = run_bench(_search(tmp_path / "b", seed_list=(1,), pipes=("S-2",)), progress=False,
                  notify=print)  # fmt: skip
    c = run_bench(_search(tmp_path / "c", seed_list=(1,), pipes=("S-1",)), progress=False,
                  notify=print)  # fmt: skip
    assert len(b.ran) == len(c.ran) == 1
    assert "seeds 0, 2" in (tmp_path / "a" / "tables.md").read_text()
    merged = collect([tmp_path / "a", tmp_path / "b", tmp_path / "c"], tmp_path / "merged")
    assert len(merged.copied) == 6 and not merged.present
    assert _rows(tmp_path / "merged") == _rows(tmp_path / "full")
    assert (tmp_path / "merged" / "tables.md").read_text() == \
        (tmp_path / "full" / "tables.md").read_text()
    again = collect([tmp_path / "a"], tmp_path / "merged")  # idempotent
    assert not again.copied and len(again.present) == 4
    # the merged store resumes like any store: nothing left to run
    assert not run_bench(_search(tmp_path / "merged", seeds=3), progress=False,
                         notify=print).ran  # fmt: skip


def test_collect_refuses_stores_of_another_budget(tmp_path):
    run_bench(_search(tmp_path / "a", seed_list=(0,), pipes=("S-1",)), progress=False,
              notify=print)  # fmt: skip
    run_bench(BenchSpec(scene="simple", out=tmp_path / "b", methods=("search",),
                        seed_list=(1,), pipes=("S-1",), steps=2), progress=False,
              notify=print)  # fmt: skip
    with pytest.raises(FproError, match="with --steps 2, not 'simple' with --steps 1"):
        collect([tmp_path / "a", tmp_path / "b"], tmp_path / "m")
    assert not (tmp_path / "m").exists()  # nothing copied


def test_install_replaces_an_unfinished_folder_never_a_finished_one(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    (src / RESULT_FILE).write_text("new")
    (src / "sub").mkdir()
    (src / "sub" / "x.txt").write_text("x")
    final = run_dir(tmp_path / "store", "m", "p", 0)
    final.mkdir(parents=True)
    (final / "checkpoint.pt").write_text("left by a killed run")
    assert install_run(final, data=pack_folder(src))
    assert sorted(p.name for p in final.rglob("*")) == [RESULT_FILE, "sub", "x.txt"]
    (src / RESULT_FILE).write_text("other")
    assert not install_run(final, source=src)
    assert (final / RESULT_FILE).read_text() == "new"
    assert [p.name for p in final.parent.iterdir()] == ["seed0"]  # no temporaries left
    incomplete = tmp_path / "incomplete"
    incomplete.mkdir()
    with pytest.raises(FproError, match=r"without its result\.json"):
        install_run(run_dir(tmp_path / "store", "m", "p", 1), source=incomplete)
    assert [p.name for p in final.parent.iterdir()] == ["seed0"]


def test_held_waits_for_the_other_writer(tmp_path):
    first = try_claim(tmp_path / "outputs")
    assert first is not None
    script = textwrap.dedent(f'''
        import time
        from pathlib import Path
        from fpro.bench.claims import held
        tick = time.time()
        with held(Path({str(tmp_path)!r}) / "outputs"):
            print(time.time() - tick)
    ''')
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    import time

    time.sleep(1.0)
    release(first)
    waited = float(child.communicate()[0])
    assert waited >= 0.9  # it could not enter while this process held the claim
    with held(tmp_path / "outputs"):
        assert claim_file(tmp_path / "outputs").exists()
    assert not claim_file(tmp_path / "outputs").exists()
    claim_file(tmp_path / "remote").write_text(json.dumps(
        {"host": "another-host", "pid": 1, "time": 0.0, "token": "x"}))
    with pytest.raises(FproError, match=r"remote\.claim: held by another-host pid 1 since"):
        with held(tmp_path / "remote", timeout_s=0.2):
            pass


def _fpro(*args: str) -> tuple[int, str]:
    try:
        main(list(args))
    except SystemExit as exc:
        return int(exc.code or 0), ""
    return 0, ""


def test_workers_without_ray_and_seed_with_seeds_are_one_line_errors(tmp_path, monkeypatch,
                                                                    capsys):
    import fpro.distributed

    monkeypatch.setattr(fpro.distributed, "ray_installed", lambda: False)
    code, _ = _fpro("bench", "--scene", "simple", "--methods", "search", "--workers", "2",
                    "--out", str(tmp_path / "x"), "--no-progress")
    assert code == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "error: --workers = 2: needs Ray, which is not installed: pip install 'fpro[dist]'"]
    code, _ = _fpro("bench", "--scene", "simple", "--seeds", "2", "--seed", "1",
                    "--out", str(tmp_path / "x"))
    assert code == 2
    assert capsys.readouterr().err.strip() == \
        "error: --seed = [1]: give --seeds N or --seed K, not both"
    assert not (tmp_path / "x").exists()


def test_collect_on_the_command_line(tmp_path, capsys):
    for seed in (0, 1):
        run_bench(_search(tmp_path / f"s{seed}", seed_list=(seed,), pipes=("S-1",)),
                  progress=False, notify=print)  # fmt: skip
    capsys.readouterr()
    code, _ = _fpro("bench", "collect", str(tmp_path / "s0"), str(tmp_path / "s1"), "--out",
                    str(tmp_path / "s0"))
    out = capsys.readouterr().out
    assert code == 0 and "1 runs copied, 1 present already" in out
    assert len(_rows(tmp_path / "s0")) == 2
    code, _ = _fpro("bench", "collect", str(tmp_path / "nowhere"), "--out", str(tmp_path / "m"))
    assert code == 2
    nowhere = tmp_path / "nowhere"
    assert capsys.readouterr().err.strip() == f"error: DIR = '{nowhere}': is not a folder"
