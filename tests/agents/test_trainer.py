"""The training loop on the toy core: learning, same-seed determinism, resume, errors."""

from __future__ import annotations

import csv
import json
import sys
import types
from typing import ClassVar

import numpy as np
import pytest
import torch

from fpro.agents.checkpoint import CHECKPOINT_FORMAT, load_torch_file
from fpro.agents.config import PPOConfig
from fpro.agents.policy import ActorCritic, load_policy
from fpro.agents.rollout import derive_seed, evaluate
from fpro.agents.trainer import COLUMNS, read_run, train_core
from fpro.errors import FproError

TIMING = {"wall_s", "steps_per_s"}


def _config(updates: int, **kw) -> PPOConfig:
    base = dict(num_envs=32, rollout_steps=64, minibatch_size=512, update_epochs=3,
                torch_threads=1, checkpoint_interval=2, seed=7)  # fmt: skip
    base.update(kw)
    return PPOConfig(total_steps=updates * base["num_envs"] * base["rollout_steps"], **base)


def _rows(path) -> list[dict[str, str]]:
    with open(path / "progress.csv", newline="") as handle:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(handle)]


class _Interrupt(Exception):
    pass


def _stop_after(update: int):
    def callback(row):
        if row["update"] == update:
            raise _Interrupt

    return callback


def test_training_improves_the_deterministic_policy(toy, toy_core_cls, tmp_path):
    factory, identity = toy
    config = _config(12, num_envs=64, minibatch_size=1024, eval_episodes=8)
    torch.manual_seed(config.seed)
    untrained = ActorCritic(toy_core_cls.obs_dim, 4, init_log_std=config.init_log_std)
    before = evaluate(toy_core_cls(16), untrained, seed=5)
    result = train_core(factory, identity, config, tmp_path)
    assert before["success"] == 0.0
    assert result.best["success"] >= 0.5
    # the saved best policy reproduces the training's evaluation when reloaded ...
    policy = load_policy(result.policy_file)
    again = evaluate(toy_core_cls(8), policy.model, seed=derive_seed(config.seed, 4))
    assert again["return"] == pytest.approx(result.best["return"], rel=1e-6)
    # ... and reaches the goal from fresh random starts the untrained policy never reaches
    # (7-10 of 16 over training seeds 0-3 and 7)
    after = evaluate(toy_core_cls(16), policy.model, seed=5)
    assert after["success"] >= 0.4
    assert after["return"] > before["return"] + 5.0
    assert policy.identity == identity
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["steps"] == result.steps == config.num_updates * config.batch_size
    assert metrics["best"]["success"] == result.best["success"] and metrics["algo"] == "fpro"


@pytest.mark.parametrize("async_rollout", [False, True])
def test_same_seed_same_progress(toy, tmp_path, async_rollout):
    factory, identity = toy
    a = train_core(factory, identity, _config(3, async_rollout=async_rollout), tmp_path / "a")
    b = train_core(factory, identity, _config(3, async_rollout=async_rollout), tmp_path / "b")
    rows_a, rows_b = _rows(tmp_path / "a"), _rows(tmp_path / "b")
    assert len(rows_a) == 3 and rows_a == rows_b
    assert list(csv.DictReader(open(tmp_path / "a" / "progress.csv")).fieldnames) == list(COLUMNS)
    other = train_core(factory, identity, _config(3, seed=8, async_rollout=async_rollout),
                       tmp_path / "c")  # fmt: skip
    assert _rows(tmp_path / "c") != rows_a
    assert a.best == b.best and other.steps == a.steps


@pytest.mark.parametrize("async_rollout", [False, True])
def test_resume_repeats_the_uninterrupted_run(toy, tmp_path, async_rollout):
    factory, identity = toy
    config = _config(6, async_rollout=async_rollout)
    full = train_core(factory, identity, config, tmp_path / "full")

    run = tmp_path / "run"
    with pytest.raises(_Interrupt):
        train_core(factory, identity, config, run, callbacks=[_stop_after(3)])
    assert len(_rows(run)) == 3  # the CSV is ahead of the checkpoint (update 2)
    assert load_torch_file(run / "checkpoint.pt", CHECKPOINT_FORMAT)["update"] == 2
    assert read_run(run) == (config, identity)
    resumed = train_core(factory, identity, config, run, resume=True)
    assert resumed.resumed_from_update == 2

    rows = _rows(run)
    assert [int(r["update"]) for r in rows] == [1, 2, 3, 4, 5, 6]
    assert rows == _rows(tmp_path / "full")
    assert resumed.best == full.best
    for name in ("checkpoint.pt", "policy.pt"):
        fmt = CHECKPOINT_FORMAT if name == "checkpoint.pt" else "fpro-policy"
        got = load_torch_file(run / name, fmt)["model"]
        want = load_torch_file(tmp_path / "full" / name, fmt)["model"]
        for key in want:
            torch.testing.assert_close(got[key], want[key], rtol=0, atol=0)


def test_resume_may_extend_the_budget(toy, tmp_path):
    factory, identity = toy
    train_core(factory, identity, _config(2), tmp_path)
    longer = train_core(factory, identity, _config(4), tmp_path, resume=True)
    assert [int(r["update"]) for r in _rows(tmp_path)] == [1, 2, 3, 4]
    assert longer.steps == 4 * 32 * 64


def test_run_folder_misuse_is_a_clear_error(toy, tmp_path):
    factory, identity = toy
    with pytest.raises(FproError, match="nothing to resume"):
        train_core(factory, identity, _config(1), tmp_path, resume=True)
    train_core(factory, identity, _config(1), tmp_path)
    with pytest.raises(FproError, match="--resume"):
        train_core(factory, identity, _config(1), tmp_path)
    with pytest.raises(FproError, match="update_epochs"):
        train_core(factory, identity, _config(2, update_epochs=1), tmp_path, resume=True)
    with pytest.raises(FproError, match="task"):
        train_core(factory, {**identity, "task": "other"}, _config(2), tmp_path, resume=True)


def test_policy_act_is_clipped_and_deterministic(toy, toy_core_cls, tmp_path):
    factory, identity = toy
    result = train_core(factory, identity, _config(1), tmp_path)
    policy = load_policy(result.policy_file)
    obs = toy_core_cls(5).reset(seed=0) * 50.0  # far outside the training range
    actions = policy.act(obs)
    assert actions.shape == (5, 4) and actions.dtype == np.float32
    assert np.all(np.abs(actions) <= 1.0)
    np.testing.assert_array_equal(actions, policy.act(obs))
    assert policy.act(obs[0]).shape == (4,)
    gen = torch.Generator().manual_seed(0)
    assert not np.array_equal(policy.act(obs, deterministic=False, generator=gen), actions)


class _FakeWriter:
    """Stands in for torch.utils.tensorboard.SummaryWriter (tensorboard is optional)."""

    runs: ClassVar[list[_FakeWriter]] = []

    def __init__(self, log_dir: str, purge_step: int | None = None) -> None:
        self.log_dir, self.purge_step, self.scalars, self.closed = log_dir, purge_step, [], False
        _FakeWriter.runs.append(self)

    def add_scalar(self, tag: str, value: float, step: int) -> None:
        self.scalars.append((tag, value, step))

    def close(self) -> None:
        self.closed = True


def test_tensorboard_scalars_when_installed_and_purged_on_resume(toy, tmp_path, monkeypatch):
    fake = types.ModuleType("torch.utils.tensorboard")
    fake.SummaryWriter = _FakeWriter
    monkeypatch.setitem(sys.modules, "torch.utils.tensorboard", fake)
    _FakeWriter.runs = []
    factory, identity = toy
    config = _config(4)
    with pytest.raises(_Interrupt):
        train_core(factory, identity, config, tmp_path, callbacks=[_stop_after(3)])
    train_core(factory, identity, config, tmp_path, resume=True)
    first, second = _FakeWriter.runs
    assert first.log_dir == str(tmp_path / "tb") and first.purge_step is None
    steps = sorted({step for tag, _, step in first.scalars if tag == "fpro/mean_return"})
    assert steps == [2048, 4096, 6144]
    assert second.purge_step == 4096 + 1  # checkpoint after update 2: update 3 is redone
    assert {step for _, _, step in second.scalars} == {6144, 8192}
    assert first.closed and second.closed


def _signal_after(update: int, signum: int):
    import os

    def callback(row):
        if row["update"] == update:
            os.kill(os.getpid(), signum)

    return callback


@pytest.mark.parametrize(("signame", "async_rollout"),
                         [("SIGINT", False), ("SIGTERM", False), ("SIGINT", True)])  # fmt: skip
def test_a_signal_keeps_the_update_in_flight_and_resumes_exactly(toy, tmp_path, signame,
                                                                  async_rollout):  # fmt: skip
    import signal

    from fpro.agents.interrupt import TrainingInterrupted

    factory, identity = toy
    # checkpoints every 2 updates: update 3 is not one
    config = _config(6, async_rollout=async_rollout)
    full = train_core(factory, identity, config, tmp_path / "full")
    run = tmp_path / "run"
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(TrainingInterrupted, match="--resume"):
        train_core(factory, identity, config, run,
                   callbacks=[_signal_after(3, getattr(signal, signame))])  # fmt: skip
    assert signal.getsignal(signal.SIGINT) is before  # handlers restored
    assert load_torch_file(run / "checkpoint.pt", CHECKPOINT_FORMAT)["update"] == 3
    assert len(_rows(run)) == 3  # no completed update lost
    resumed = train_core(factory, identity, config, run, resume=True)
    assert resumed.resumed_from_update == 3
    assert _rows(run) == _rows(tmp_path / "full")
    assert resumed.best == full.best


def test_stale_temp_files_of_a_killed_run_are_removed_on_resume(toy, tmp_path):
    factory, identity = toy
    config = _config(2)
    run = tmp_path / "run"
    train_core(factory, identity, _config(2, checkpoint_interval=1), run)
    stale = [run / ".progress.csv.abc123.tmp", run / ".checkpoint.pt.x9.tmp"]
    for file in stale:
        file.write_text("half")
    keep = run / ".notes.tmp"
    keep.write_text("mine")
    train_core(factory, identity, config.model_copy(update={"total_steps": 3 * 32 * 64,
               "checkpoint_interval": 1}), run, resume=True)  # fmt: skip
    assert not any(file.exists() for file in stale)
    assert keep.exists()  # only fpro's own temporary files go


def test_the_update_runs_with_its_own_thread_count(toy, tmp_path, monkeypatch):
    import fpro.agents.collectors as collectors
    import fpro.agents.trainer as trainer

    seen: list[tuple[str, int]] = []
    collect, update = collectors.collect_rollout, trainer.ppo_update

    def spy(name, fn):
        def wrapper(*args, **kwargs):
            seen.append((name, torch.get_num_threads()))
            return fn(*args, **kwargs)

        return wrapper

    monkeypatch.setattr(collectors, "collect_rollout", spy("collect", collect))
    monkeypatch.setattr(trainer, "ppo_update", spy("update", update))
    before = torch.get_num_threads()
    train_core(*toy, _config(2, torch_threads=1, update_threads=2), tmp_path / "two")
    assert seen == [("collect", 1), ("update", 2)] * 2
    assert torch.get_num_threads() == before
    seen.clear()
    train_core(*toy, _config(1, torch_threads=1), tmp_path / "default")
    assert seen == [("collect", 1), ("update", 1)]  # None: torch_threads


def test_the_rollout_worker_lags_one_update_and_reports_its_failure(toy, tmp_path):
    factory, identity = toy
    inline = train_core(factory, identity, _config(3), tmp_path / "inline")
    worker = train_core(factory, identity, _config(3, async_rollout=True), tmp_path / "worker")
    rows_inline, rows_worker = _rows(tmp_path / "inline"), _rows(tmp_path / "worker")
    # the first rollout is the same (both with the initial policy) ...
    assert rows_worker[0]["mean_return"] == rows_inline[0]["mean_return"]
    assert rows_worker[1]["mean_return"] != rows_inline[1]["mean_return"]
    assert worker.steps == inline.steps
    # ... and the worker's second rollout is the initial policy's too: the one-update lag
    from fpro.agents.collectors import InlineRollouts

    config = _config(3, async_rollout=True)
    torch.manual_seed(config.seed)  # the trainer's initial policy
    untrained = ActorCritic(factory(1, 0, False).obs_dim, 4, config.hidden_sizes,
                            config.init_log_std, config.norm_obs)  # fmt: skip
    core = factory(config.num_envs, derive_seed(config.seed, 0), False)
    again = InlineRollouts(core, untrained, config, None).next(1, torch.Generator())
    lagged = float(np.mean(again.episodes["episode_return"]))
    assert float(rows_worker[1]["mean_return"]) == pytest.approx(lagged, rel=1e-9)
    # the third rollout ran with the policy after one update (a run checkpointed there)
    with pytest.raises(_Interrupt):
        train_core(factory, identity, config.model_copy(update={"checkpoint_interval": 1}),
                   tmp_path / "cut", callbacks=[_stop_after(1)])  # fmt: skip
    stored = load_torch_file(tmp_path / "cut" / "checkpoint.pt", CHECKPOINT_FORMAT)
    assert stored["update"] == 1
    untrained.load_state_dict(stored["model"])
    again = InlineRollouts(core, untrained, config, None).next(2, torch.Generator())
    lagged = float(np.mean(again.episodes["episode_return"]))
    assert float(rows_worker[2]["mean_return"]) == pytest.approx(lagged, rel=1e-9)

    def broken(num_envs, seed, record):
        core = factory(num_envs, seed, record)
        if num_envs == 32:  # the rollout core, not the evaluation's
            core.step = lambda actions: (_ for _ in ()).throw(ValueError("boom in step"))
        return core

    with pytest.raises(RuntimeError, match=r"rollout worker failed(.|\n)*boom in step"):
        train_core(broken, identity, _config(2, async_rollout=True), tmp_path / "broken")


_KILLED_TRAINER = """
import sys
sys.path.insert(0, {tests!r})
from conftest import TOY_IDENTITY, toy_factory
from fpro.agents.config import PPOConfig
from fpro.agents.trainer import train_core

def ready(row):
    if row["update"] == 1:
        print("ready", flush=True)

config = PPOConfig(total_steps=10_000 * 32 * 64, num_envs=32, rollout_steps=64,
                   minibatch_size=512, update_epochs=3, async_rollout=True)
train_core(toy_factory, dict(TOY_IDENTITY), config, {out!r}, callbacks=[ready])
"""


def _running(pid: int) -> bool:
    """Whether process ``pid`` exists and has not ended (a zombie waits to be reaped)."""
    from pathlib import Path

    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rpartition(")")[2].split()[0] != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the worker forks (Linux)")
def test_the_rollout_worker_ends_when_its_trainer_is_killed(tmp_path):
    import os
    import signal
    import subprocess
    import time
    from pathlib import Path

    code = _KILLED_TRAINER.format(tests=str(Path(__file__).parent), out=str(tmp_path / "run"))
    trainer = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert trainer.stdout.readline().strip() == "ready"
        children = Path(f"/proc/{trainer.pid}/task/{trainer.pid}/children").read_text().split()
        assert len(children) == 1  # the rollout worker
        worker = int(children[0])
        os.kill(trainer.pid, signal.SIGKILL)  # no clean-up code runs in the trainer
        trainer.wait(timeout=10)
        deadline = time.monotonic() + 20.0
        while _running(worker) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _running(worker), "the rollout worker outlived its trainer"
    finally:
        trainer.kill()
        trainer.stdout.close()


def test_without_fork_the_rollout_worker_option_trains_in_line(toy, tmp_path, monkeypatch):
    import fpro.agents.trainer as trainer

    def no_worker(*args, **kwargs):
        raise AssertionError("a worker was started where no process can be forked")

    monkeypatch.setattr(trainer, "can_fork", lambda: False)
    monkeypatch.setattr(trainer, "WorkerRollouts", no_worker)
    result = train_core(*toy, _config(2, async_rollout=True), tmp_path)
    assert result.updates == 2
