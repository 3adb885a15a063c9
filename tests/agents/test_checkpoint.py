"""Checkpoint and policy files: round trip, and one-line errors for bad files."""

from __future__ import annotations

import datetime

import numpy as np
import pytest
import torch

from fpro.agents.checkpoint import (
    CHECKPOINT_FORMAT,
    POLICY_FORMAT,
    load_torch_file,
    save_torch_file,
)
from fpro.agents.config import PPOConfig
from fpro.agents.policy import ActorCritic, Policy, load_policy
from fpro.agents.trainer import policy_payload
from fpro.errors import FproError


@pytest.fixture
def policy_file(tmp_path):
    torch.manual_seed(0)
    model = ActorCritic(6, 4, norm_obs=True)
    model.normalizer.update(torch.randn(100, 6) * 3 + 1)
    path = tmp_path / "policy.pt"
    identity = {"scene": "simple", "task": "Pipe-1", "env_config": {"s_max_mm": 20.0}}
    save_torch_file(path, POLICY_FORMAT, policy_payload(model, PPOConfig(norm_obs=True), identity))
    return path, model, identity


def test_policy_round_trip(policy_file):
    path, model, identity = policy_file
    policy = load_policy(path)
    assert isinstance(policy, Policy) and policy.identity == identity
    obs = np.random.default_rng(0).normal(size=(7, 6)).astype(np.float32)
    with torch.no_grad():
        expected = model.mean(model.normalizer(torch.from_numpy(obs))).clamp(-1, 1).numpy()
    np.testing.assert_array_equal(policy.act(obs), expected)
    torch.testing.assert_close(policy.model.normalizer.mean, model.normalizer.mean)
    # plain torch can read it with the safe loader
    assert torch.load(path, weights_only=True)["format"] == POLICY_FORMAT
    assert path.stat().st_size < 500_000


def test_a_critic_of_its_own_size_round_trips(tmp_path):
    config = PPOConfig(critic_hidden_sizes=(32,))
    model = ActorCritic(6, 4, config.hidden_sizes, critic_hidden_sizes=config.critic_hidden_sizes)
    assert [layer.out_features for layer in model.critic[::2]] == [32, 1]
    path = tmp_path / "policy.pt"
    save_torch_file(path, POLICY_FORMAT, policy_payload(model, config, {"task": "t"}))
    loaded = load_policy(path).model
    obs = torch.randn(5, 6)
    torch.testing.assert_close(loaded.value(obs), model.value(obs), rtol=0, atol=0)


def test_corrupt_and_truncated_files_raise_fpro_error(policy_file, tmp_path):
    path, _, _ = policy_file
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"definitely not a torch file")
    with pytest.raises(FproError, match=r"junk\.pt: not an fpro policy \(not a torch file\)"):
        load_policy(junk)
    cut = tmp_path / "cut.pt"
    cut.write_bytes(path.read_bytes()[:2000])
    with pytest.raises(FproError, match=r"cut\.pt"):
        load_policy(cut)
    with pytest.raises(FproError, match="no such policy file"):
        load_policy(tmp_path / "missing.pt")


def test_foreign_files_raise_fpro_error(policy_file, tmp_path):
    path, _, _ = policy_file
    plain = tmp_path / "plain.pt"
    torch.save({"weights": torch.zeros(3)}, plain)
    with pytest.raises(FproError, match="no 'format' tag"):
        load_policy(plain)
    unsafe = tmp_path / "unsafe.pt"
    torch.save({"format": POLICY_FORMAT, "obj": datetime.date(2020, 1, 1)}, unsafe)
    with pytest.raises(FproError, match=r"unsafe\.pt: refused: the file would run code "
                       r"\(GLOBAL datetime\.date\)"):  # fmt: skip
        load_policy(unsafe)  # weights_only refuses arbitrary objects
    shell = tmp_path / "shell.pt"
    shell.write_bytes(b"cposix\nsystem\n(S'echo pwned'\ntR.")  # a protocol-0 pickle
    with pytest.raises(FproError, match=r"shell\.pt: refused: the file would run code "
                       r"\(GLOBAL posix\.system\)"):  # fmt: skip
        load_policy(shell)
    with pytest.raises(FproError, match="expected an fpro training checkpoint"):
        load_torch_file(path, CHECKPOINT_FORMAT)
    future = tmp_path / "future.pt"
    torch.save({"format": POLICY_FORMAT, "version": 99}, future)
    with pytest.raises(FproError, match="version 99"):
        load_policy(future)
    damaged = tmp_path / "damaged.pt"
    save_torch_file(damaged, POLICY_FORMAT, {"model": {}, "obs_dim": 6, "act_dim": 4})
    with pytest.raises(FproError, match="damaged fpro policy"):
        load_policy(damaged)
