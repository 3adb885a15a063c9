"""``fpro sweep``: the sweep file's checks, pruning on the curve, resume after a kill, the
best config as a ``fpro train --config`` file, and one real tiny study (Ray: optional)."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

optuna = pytest.importorskip("optuna")

from fpro.agents.run_config import load_run_config  # noqa: E402
from fpro.cli import main  # noqa: E402
from fpro.sweep.config import load_sweep  # noqa: E402
from fpro.sweep.study import (  # noqa: E402
    BEST_FILE,
    CURVES_PNG,
    PLOT_HTML,
    PLOT_PNG,
    TRIALS_CSV,
    locate,
    open_study,
    optimise,
    trial_settings,
)

#: A real training of a few hundred steps per evaluation (simple S-1: 79 steps per row).
TINY = """\
scene: simple
pipe: S-1
trials: {trials}
metric: eval_l_align
direction: minimize
heartbeat_s: 1
base:
  ppo: {{total_steps: 1900, num_envs: 8, minibatch_size: 256, update_epochs: 2}}
space:
  learning_rate: {{low: 1.0e-4, high: 3.0e-3, log: true}}
  ppo.clip_coef: {{low: 0.1, high: 0.3}}
  env.reward.w_goal: {{choices: [0.5, 1.0]}}
pruner: {{startup_trials: 2, warmup_evaluations: 1}}
"""


def _write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    file = tmp_path / name
    file.write_text(text)
    return file


def _fpro(capsys, *args: str) -> tuple[int, str, str]:
    try:
        main(list(args))
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize(("space", "message"), [
    ("nope: {low: 0, high: 1}", "space.nope = 0: no such setting in ppo or env"),
    ("ppo.clip_coeff: {low: 0.1, high: 0.2}",
     "space.ppo.clip_coeff = 0.1: Extra inputs are not permitted"),
    ("clip_coef: {low: -1.0, high: 0.2}", "space.clip_coef = -1.0: "),
    ("clip_coef: {low: 0.3, high: 0.2}",
     "space.clip_coef = {'low': 0.3, 'high': 0.2}: Value error, low must not exceed high"),
])  # fmt: skip
def test_a_bad_space_is_a_one_line_error_naming_file_and_key(tmp_path, capsys, space, message):
    file = _write(tmp_path, f"pipe: S-1\nspace:\n  {space}\n")
    code, _, err = _fpro(capsys, "sweep", "--config", str(file), "--out", str(tmp_path / "o"))
    assert code == 2
    (line,) = err.strip().splitlines()
    assert line.startswith(f"error: {file}: ") and message in line, line
    assert not (tmp_path / "o").exists()


def test_an_unknown_metric_or_section_is_refused(tmp_path):
    from fpro.errors import InputError

    with pytest.raises(InputError, match=r"metric 'eval_reward' is not a progress\.csv column"):
        load_sweep(_write(tmp_path, "pipe: S-1\nmetric: eval_reward\nspace: {lr: {low: 0, "
                                    "high: 1}}\n"))  # fmt: skip
    with pytest.raises(InputError, match=r"metric = 'eval_return': is measured in the reward "
                                         r"that w_goal changes"):
        load_sweep(_write(tmp_path, "pipe: S-1\nspace: {w_goal: {low: 0.5, high: 2.0}}\n"))
    with pytest.raises(InputError, match="base: unknown section 'train'"):
        load_sweep(_write(tmp_path, "pipe: S-1\nbase: {train: {}}\nspace: {lr: {low: 0, "
                                    "high: 1}}\n"))  # fmt: skip


#: A stand-in for ``fpro.agents.train`` (real sampling, storage and pruning; no training):
#: the curve's value at evaluation k is ``learning_rate * 1000 + k``; a trial with
#: ``SLEEP_TRIAL`` set sleeps in that trial (to be killed there).
FAKE_TRAIN = textwrap.dedent('''
    import os, time
    import fpro.agents

    def fake_train(scene, pipe, config, out_dir, resume=False, progress=True, *,
                   env_config=None, callbacks=(), notify=None):
        if os.environ.get("SLEEP_TRIAL") and out_dir.name == os.environ["SLEEP_TRIAL"]:
            time.sleep(120)
        for k in range(1, 4):
            for cb in callbacks:
                cb({"steps": k * 100, "eval_return": config.learning_rate * 1000 + k})
''')
#: Installs the stand-in in a child process (a test uses monkeypatch instead).
INSTALL = "fpro.agents.train = fake_train\n"


def _fake(monkeypatch) -> None:
    namespace: dict[str, object] = {}
    exec(FAKE_TRAIN, namespace)  # defines fake_train
    import fpro.agents

    monkeypatch.setattr(fpro.agents, "train", namespace["fake_train"])


def _curve_sweep(tmp_path: Path, trials: int) -> Path:
    return _write(tmp_path, textwrap.dedent(f"""\
        pipe: S-1
        trials: {trials}
        heartbeat_s: 1
        space:
          learning_rate: {{low: 1.0e-4, high: 1.0e-2, log: true}}
        pruner: {{startup_trials: 2, warmup_evaluations: 0}}
    """), "curve.yaml")  # fmt: skip


def test_median_pruning_on_the_curve_and_the_value_is_the_best_report(tmp_path, monkeypatch):
    _fake(monkeypatch)
    file = _curve_sweep(tmp_path, 12)
    sweep = load_sweep(file)
    where = locate(sweep, file, tmp_path / "study")
    assert optimise(sweep, where) == 12
    study = open_study(sweep, where)
    states = [t.state.name for t in study.trials]
    assert states.count("COMPLETE") + states.count("PRUNED") == 12
    for t in study.trials:
        lr = t.params["learning_rate"]
        curve = {k: lr * 1000 + k for k in range(1, 4)}
        assert t.intermediate_values == {k: curve[k] for k in t.intermediate_values}
        if t.state.name == "COMPLETE":
            assert t.value == pytest.approx(curve[3])  # the best (last) report
            assert len(t.intermediate_values) == 3
        else:  # pruned at its first report: below the earlier completed trials' median
            assert len(t.intermediate_values) == 1
            firsts = [u.intermediate_values[1] for u in study.trials[: t.number]
                      if u.state.name == "COMPLETE"]  # fmt: skip
            assert t.intermediate_values[1] < np.median(firsts)
    assert "PRUNED" in states  # TPE with 10 trials after 2 startup ones prunes some


@pytest.mark.slow
def test_a_killed_study_resumes_and_retries_the_killed_trial(tmp_path, monkeypatch):
    file = _curve_sweep(tmp_path, 4)
    out = tmp_path / "study"
    script = FAKE_TRAIN + INSTALL + textwrap.dedent(f'''
        from pathlib import Path
        from fpro.sweep.config import load_sweep
        from fpro.sweep.study import locate, optimise
        sweep = load_sweep(Path({str(file)!r}))
        optimise(sweep, locate(sweep, Path({str(file)!r}), Path({str(out)!r})))
    ''')
    env = {**os.environ, "SLEEP_TRIAL": "0002", "NUMBA_NUM_THREADS": "1"}
    sweep = load_sweep(file)
    where = locate(sweep, file, out)
    open_study(sweep, where)  # the storage exists before two processes open it
    child = subprocess.Popen([sys.executable, "-c", script], env=env)
    deadline = time.time() + 120

    def third_trial_training() -> bool:
        """Trial 2 exists and has drawn its values (it sleeps in training then)."""
        if not (out / "study.db").is_file():
            return False
        trials = open_study(sweep, where).trials
        return len(trials) >= 3 and bool(trials[2].params)

    while not third_trial_training():  # a kill before the draw would leave no values
        assert time.time() < deadline and child.poll() is None
        time.sleep(0.5)
    child.send_signal(signal.SIGKILL)
    child.wait()
    study = open_study(sweep, where)
    assert [t.state.name for t in study.trials] == ["COMPLETE", "COMPLETE", "RUNNING"]
    killed = study.trials[2].params
    time.sleep(3 * sweep.heartbeat_s + 1)  # its heartbeat is stale now
    _fake(monkeypatch)
    optimise(sweep, where)
    study = open_study(sweep, where)
    states = [t.state.name for t in study.trials]
    assert states[2] == "FAIL"
    assert sum(s in ("COMPLETE", "PRUNED") for s in states) == 4
    assert study.trials[3].params == killed  # the killed trial is tried again


@pytest.mark.slow
def test_a_tiny_real_study_writes_a_best_config_fpro_train_reads(tmp_path, capsys):
    file = _write(tmp_path, TINY.format(trials=2))
    out = tmp_path / "study"
    code, text, err = _fpro(capsys, "sweep", "--config", str(file), "--out", str(out))
    assert code == 0, err
    assert "2 of 2 trials completed or pruned" in text
    with open(out / TRIALS_CSV, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["state"] for r in rows] == ["COMPLETE", "COMPLETE"]  # none pruned: 2 startup trials
    assert all(int(r["evaluations"]) == 3 for r in rows)  # 1900 steps: 3 updates of 632
    sweep = load_sweep(file)
    study = open_study(sweep, locate(sweep, file, out))
    best = study.best_trial
    assert best.value == min(float(r["value"]) for r in rows)
    ppo, env = load_run_config(out / BEST_FILE)  # what fpro train --config reads
    assert (ppo, env) == trial_settings(sweep, best.params)
    assert ppo.learning_rate == best.params["learning_rate"]
    assert env.reward.w_goal == best.params["env.reward.w_goal"]
    assert ppo.num_envs == 8
    assert "plotly" in (out / PLOT_HTML).read_text()[:100_000]
    assert (out / PLOT_PNG).read_bytes()[:4] == b"\x89PNG"
    assert (out / CURVES_PNG).read_bytes()[:4] == b"\x89PNG"
    # run again: the study is complete, nothing trains, the same best
    code, text, _ = _fpro(capsys, "sweep", "--config", str(file), "--out", str(out))
    assert code == 0 and f"best: trial {best.number}" in text
    assert len(open_study(sweep, locate(sweep, file, out)).trials) == 2


@pytest.mark.slow
def test_trials_as_ray_tasks_share_one_study(tmp_path, capsys):
    pytest.importorskip("ray")
    file = _write(tmp_path, TINY.format(trials=2))
    out = tmp_path / "study"
    code, _, err = _fpro(capsys, "sweep", "--config", str(file), "--out", str(out),
                         "--workers", "2")
    assert code == 0, err
    with open(out / TRIALS_CSV, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) >= 2 and sum(r["state"] in ("COMPLETE", "PRUNED") for r in rows) >= 2
    assert sorted(p.name for p in (out / "trials").iterdir()) == [
        f"{int(r['number']):04d}" for r in rows]
