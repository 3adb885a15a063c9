"""The clipped PPO loss of FPRO-PPO and its gradient, written out by hand.

The loss (Section 3.3.2 with the stored noise z of ``fpro.agents.ppo``) is

    L = mean_i w_i max(-A_i r_i, -A_i clip(r_i, 1 - c, 1 + c)) + c_v L_V - c_e H,
    r_i = N(a_i; mu(o_i) + z_i, sigma^2) / pi_old(a_i | o_i),

with w_i = 1 on-policy, or pi_old / pi_behaviour in the decoupled objective
(``fpro.agents.ppo.proximal``),

with L_V = 0.5 mean (V(o) - R)^2 (or its clipped form) and H the Gaussian's entropy.
Its gradient with respect to mu, log sigma and V is closed-form, and the actor and critic
are chains of ``nn.Linear`` and ``nn.Tanh``, so the backward pass is a few matrix products
per layer. Written by hand because it is measurably faster than autograd on these small
networks: 3.80 against 4.00 ms for a minibatch of 1,024 and 1.02 against 1.47 ms for the
192 samples a 3,264-sample rollout leaves over, on one core (docs/benchmarks.md,
"Training throughput"); ``tests/agents/test_ppo_grad.py`` checks it against autograd.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import torch
from torch import nn

from fpro.agents.policy import gaussian_entropy, gaussian_log_prob, standard_log_prob

if TYPE_CHECKING:
    from fpro.agents.ppo import Batch


@dataclass
class LossTerms:
    """The loss and its parts on one minibatch (detached, for logging)."""

    loss: torch.Tensor
    policy_loss: torch.Tensor
    value_loss: torch.Tensor
    entropy: torch.Tensor
    approx_kl: torch.Tensor
    clip_frac: torch.Tensor


def layer_chain(modules: Iterable[nn.Module]) -> list[nn.Module]:
    """The ``nn.Linear`` and ``nn.Tanh`` layers of ``modules`` in order, nested
    ``nn.Sequential`` flattened; TypeError for any other layer."""
    layers: list[nn.Module] = []
    for module in modules:
        if isinstance(module, nn.Sequential):
            layers.extend(layer_chain(module))
        elif isinstance(module, nn.Linear | nn.Tanh):
            layers.append(module)
        else:
            raise TypeError(f"no hand-written gradient for {type(module).__name__}")
    return layers


def minibatch_tanh(x: torch.Tensor) -> torch.Tensor:
    """tanh(x) as 2 sigmoid(2x) - 1, in place on ``x``: within 2e-7 of ``torch.tanh`` and
    2.4x faster on a 1,024 x 128 minibatch where torch's tanh has no vector kernel (AVX2:
    176 against 409 us, docs/benchmarks.md, "The update on an AVX2 machine"); the rollout's
    few rows keep ``nn.Tanh``, which is faster there."""
    return torch.sigmoid_(x.mul_(2.0)).mul_(2.0).sub_(1.0)


def _forward(layers: Sequence[nn.Module], x: torch.Tensor) -> tuple[torch.Tensor, list]:
    """The chain's output and the input of each linear layer (kept for the backward)."""
    inputs = []
    for layer in layers:
        if isinstance(layer, nn.Linear):
            inputs.append(x)
            x = torch.addmm(layer.bias, x, layer.weight.t())
        else:
            x = minibatch_tanh(x)
    return x, inputs


def _backward(layers: Sequence[nn.Module], inputs: list, grad: torch.Tensor) -> None:
    """Set ``.grad`` of every linear layer from the gradient ``grad`` of the chain's output.

    The chain alternates linear layers and tanh, so the input of linear layer k > 0 is the
    tanh output h of layer k - 1, whose derivative is 1 - h^2 (aten's fused
    ``tanh_backward``).
    """
    linears = [layer for layer in layers if isinstance(layer, nn.Linear)]
    for k in range(len(linears) - 1, -1, -1):
        linear, x = linears[k], inputs[k]
        linear.weight.grad = torch.mm(grad.t(), x)
        linear.bias.grad = grad.sum(0)
        if k:
            grad = torch.ops.aten.tanh_backward(torch.mm(grad, linear.weight), x)


def model_chains(model: nn.Module) -> tuple[list[nn.Module], list[nn.Module]]:
    """The actor's and the critic's layer chains of ``model`` (its ``actor_modules()`` and
    ``critic``); ValueError unless each alternates Linear and Tanh, Linear at both ends."""
    chains = layer_chain(model.actor_modules()), layer_chain([model.critic])
    for layers in chains:
        kinds = [isinstance(layer, nn.Linear) for layer in layers]
        alternate = all(a != b for a, b in itertools.pairwise(kinds))
        if not (kinds and kinds[0] and kinds[-1] and alternate):
            raise ValueError("the hand-written gradient needs Linear (Tanh Linear)* chains")
    return chains


@torch.no_grad()
def loss_and_grads(
    model: nn.Module,
    actor: Sequence[nn.Module],
    critic: Sequence[nn.Module],
    batch: Batch,
    clip_coef: float,
    vf_coef: float,
    ent_coef: float,
    clip_vloss: bool,
    norm_adv: bool,
) -> LossTerms:
    """The loss terms on ``batch``; sets ``.grad`` of the ``actor`` and ``critic`` chains
    (:func:`layer_chain`) and of ``model.log_std`` to the loss's gradient."""
    mu, actor_inputs = _forward(actor, batch.obs)
    value, critic_inputs = _forward(critic, batch.obs)
    value = value.squeeze(-1)
    log_std = model.log_std
    inv_var = torch.exp(-2.0 * log_std)
    diff = batch.actions - mu - batch.noise
    z2 = diff.square() * inv_var
    log_ratio = standard_log_prob(z2, log_std) - batch.log_probs
    ratio = log_ratio.exp()
    n = ratio.shape[0]

    adv = batch.advantages
    if norm_adv and n > 1:
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    unclipped = -adv * ratio
    clipped = -adv * ratio.clamp(1.0 - clip_coef, 1.0 + clip_coef)
    # d max(.)/d r: -A where the unclipped term is the larger (inside the clip range both
    # are equal and their gradients add up to -A), else 0 (clip is flat outside).
    d_log_ratio = torch.where(unclipped >= clipped, -adv, 0.0).mul_(ratio).div_(n)
    surrogate = torch.maximum(unclipped, clipped)
    if batch.weights is not None:  # the decoupled objective's pi_prox / pi_behaviour
        d_log_ratio.mul_(batch.weights)
        surrogate = surrogate * batch.weights
    d_mu = d_log_ratio[:, None] * diff * inv_var
    log_std.grad = (d_log_ratio[:, None] * (z2 - 1.0)).sum(0) - ent_coef

    error = value - batch.returns
    worst, d_value = error.square(), error
    if clip_vloss:
        change = value - batch.values
        clipped_error = batch.values + change.clamp(-clip_coef, clip_coef) - batch.returns
        larger = clipped_error.square() > worst
        worst = torch.where(larger, clipped_error.square(), worst)
        # where the clip binds, the clipped error does not move with V
        d_value = torch.where(larger, clipped_error * (change.abs() <= clip_coef), error)
    _backward(actor, actor_inputs, d_mu)
    _backward(critic, critic_inputs, d_value.mul_(vf_coef / n)[:, None])

    policy_loss = surrogate.mean()
    value_loss = 0.5 * worst.mean()
    entropy = gaussian_entropy(log_std)
    return LossTerms(
        loss=policy_loss + vf_coef * value_loss - ent_coef * entropy,
        policy_loss=policy_loss,
        value_loss=value_loss,
        entropy=entropy,
        approx_kl=((ratio - 1.0) - log_ratio).mean(),
        clip_frac=((ratio - 1.0).abs() > clip_coef).float().mean(),
    )


def reference_loss(
    model: nn.Module,
    batch: Batch,
    clip_coef: float,
    vf_coef: float,
    ent_coef: float,
    clip_vloss: bool,
    norm_adv: bool,
) -> torch.Tensor:
    """The same loss in autograd operations: the oracle that ``loss_and_grads`` is tested
    and timed against (``tests/agents/test_ppo_grad.py``, ``benchmarks/bench_ppo_update.py``)."""
    mean = model.mean(batch.obs) + batch.noise
    log_ratio = gaussian_log_prob(batch.actions, mean, model.log_std) - batch.log_probs
    ratio = log_ratio.exp()
    adv = batch.advantages
    if norm_adv and adv.numel() > 1:
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    pg = torch.max(-adv * ratio, -adv * ratio.clamp(1 - clip_coef, 1 + clip_coef))
    pg = (pg if batch.weights is None else pg * batch.weights).mean()
    value = model.value(batch.obs)
    error = (value - batch.returns).square()
    if clip_vloss:
        clipped = batch.values + (value - batch.values).clamp(-clip_coef, clip_coef)
        error = torch.max(error, (clipped - batch.returns).square())
    return pg + vf_coef * 0.5 * error.mean() - ent_coef * gaussian_entropy(model.log_std)
