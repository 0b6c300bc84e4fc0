"""PPO's update (paper II.A.2, CleanRL's recipe) in one place: advantages by GAE, the loss (the
clipped surrogate, the critic's MSE, the entropy bonus and the two off-by-default experiment
terms), and minibatch epochs -- one epoch loop, run eagerly (autograd on the flat parameters) or
traced into one graph per epoch by torch.compile (:class:`CompiledEpoch`; the same maths)."""

from __future__ import annotations

import math
import sys
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from rfppo.train.optimiser import adam_step, clip_by_network

if TYPE_CHECKING:
    from rfppo.train.networks import ActorCritic
    from rfppo.train.optimiser import FlatAdam
    from rfppo.train.rollout import RolloutBatch

LOSS_NAMES = ("policy_loss", "value_loss", "entropy", "approx_kl", "clipfrac", "distill_loss", "smooth_loss")


def _torch():
    import torch

    return torch


class UpdateBatch(NamedTuple):
    """A rollout as the update's rows [B, ...] (torch tensors; B = num_envs * num_steps)."""

    obs: Any
    actions: Any
    log_probs: Any        # of the actions when sampled
    advantages: Any
    returns: Any
    teacher_actions: Any  # filter distillation's targets, where teacher_mask is 1
    teacher_mask: Any
    next_obs: Any         # temporal smoothness: the row's next observation, where smooth_mask is 1
    smooth_mask: Any


class LossWeights(NamedTuple):
    clip_coef: float
    ent_coef: float
    distill_weight: float  # experiment, 0: off
    smooth_weight: float   # experiment, 0: off


def compute_gae(rewards: np.ndarray, values: np.ndarray, dones: np.ndarray, next_value: np.ndarray, gamma: float,
                gae_lambda: float) -> tuple[np.ndarray, np.ndarray]:
    """Advantages and returns [T, N] (float64) by generalised advantage estimation; dones[t]
    marks an episode that ended at step t (its next value is not bootstrapped)."""
    steps = len(rewards)
    advantages = np.zeros(rewards.shape)
    last = np.zeros(rewards.shape[1:])
    for t in reversed(range(steps)):
        next_values = next_value if t == steps - 1 else values[t + 1]
        nonterminal = 1.0 - dones[t]
        delta = rewards[t] + gamma * next_values * nonterminal - values[t]
        last = delta + gamma * gae_lambda * nonterminal * last
        advantages[t] = last
    return advantages, advantages + values


def next_observations(obs: np.ndarray, dones: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For the temporal smoothness term (docs/model.md 6.8): each row's next observation in the
    rollout [T, N, D] (float32) and a mask [T, N] that is 1 where it belongs to the same episode
    (not after the last step, whose next observation the rollout does not hold, nor where the
    episode ended)."""
    next_obs = np.empty_like(obs, dtype=np.float32)
    next_obs[:-1], next_obs[-1] = obs[1:], obs[-1]
    mask = np.zeros(dones.shape, np.float32)
    mask[:-1] = 1.0 - np.asarray(dones[:-1], np.float32)
    return next_obs, mask


def update_batch(rollout: RolloutBatch, advantages: np.ndarray, returns: np.ndarray) -> UpdateBatch:
    torch = _torch()
    rows = rollout.obs.shape[0] * rollout.obs.shape[1]
    next_obs, smooth_mask = next_observations(rollout.obs, rollout.dones)
    return UpdateBatch(
        torch.from_numpy(rollout.obs.reshape(rows, -1)), torch.from_numpy(rollout.actions.reshape(rows, -1)),
        torch.from_numpy(rollout.log_probs.reshape(-1)), torch.from_numpy(advantages.reshape(-1).astype(np.float32)),
        torch.from_numpy(returns.reshape(-1).astype(np.float32)),
        torch.from_numpy(np.ascontiguousarray(rollout.teacher_actions, np.float32).reshape(rows, -1)),
        torch.from_numpy(np.ascontiguousarray(rollout.teacher_mask, np.float32).reshape(-1)),
        torch.from_numpy(next_obs.reshape(rows, -1)), torch.from_numpy(smooth_mask.reshape(-1)))


def ppo_loss(mean, value, log_std, mb: UpdateBatch, weights: LossWeights, next_mean=None):
    """(loss, stats) of one minibatch: clipped surrogate (paper II.A.2) with advantages
    normalised over the minibatch, MSE value loss, minus the entropy bonus. stats: LOSS_NAMES.

    Filter distillation (docs/model.md 6.6): on the rows where teacher_mask is 1 the safety filter
    flew another field than the sampled action; the actor's mean is pulled toward it by
    distill_weight times the squared distance, averaged over those rows (0 where there are none).

    Temporal smoothness (docs/model.md 6.8; CAPS, Mysore et al., ICRA 2021): next_mean is the
    actor's mean at each row's next observation (same episode where smooth_mask is 1); the loss
    adds smooth_weight times their squared distance, averaged over those rows."""
    torch = _torch()
    half_log_2pi = 0.5 * math.log(2 * math.pi)
    logp = ((-0.5 * ((mb.actions - mean) * torch.exp(-log_std)) ** 2).sum(-1)
            - (log_std.sum() + mean.shape[-1] * half_log_2pi))
    log_ratio = logp - mb.log_probs
    ratio = log_ratio.exp()
    a = (mb.advantages - mb.advantages.mean()) / (mb.advantages.std() + 1e-8)
    clip = weights.clip_coef
    pg_loss = torch.max(-a * ratio, -a * ratio.clamp(1 - clip, 1 + clip)).mean()
    entropy = (0.5 + half_log_2pi + log_std).sum()
    v_loss = 0.5 * ((value - mb.returns) ** 2).mean()
    distill = masked_squared_distance(mean, mb.teacher_actions, mb.teacher_mask)
    smooth = (masked_squared_distance(mean, next_mean, mb.smooth_mask) if next_mean is not None
              else torch.zeros((), dtype=mean.dtype))
    with torch.no_grad():
        stats = torch.stack((pg_loss, v_loss, entropy, ((ratio - 1) - log_ratio).mean(),
                             ((ratio - 1).abs() > clip).float().mean(), distill, smooth))
    loss = pg_loss - weights.ent_coef * entropy + v_loss
    return loss + weights.distill_weight * distill + weights.smooth_weight * smooth, stats


def masked_squared_distance(x, target, mask):
    """The mean over rows with mask 1 of ||x - target||^2 (0 without such rows): filter
    distillation's and temporal smoothness's term."""
    return (mask * ((x - target) ** 2).sum(-1)).sum() / mask.sum().clamp(min=1.0)


def minibatch_slices(batch_size: int, minibatch_size: int) -> list[tuple[int, int]]:
    """The (start, end) rows of an epoch's minibatches (the last one may be shorter)."""
    return [(start, min(start + minibatch_size, batch_size)) for start in range(0, batch_size, minibatch_size)]


def run_epoch(minibatch_step, state, batch: UpdateBatch, permutation, slices):
    """One epoch: every minibatch (rows permutation[start:end]) of the batch in turn through
    minibatch_step(state, k, minibatch) -> (state, stats); returns the state and the stats."""
    stats = []
    for k, (start, end) in enumerate(slices):
        idx = permutation[start:end]
        state, s = minibatch_step(state, k, UpdateBatch(*(b[idx] for b in batch)))
        stats.append(s)
    return state, stats


class PPOUpdate:
    """The update of the networks from one rollout; returns the mean losses (LOSS_NAMES and
    explained_variance)."""

    def __init__(self, cfg, nets: ActorCritic, optimizer: FlatAdam):
        self.cfg, self.nets, self.optimizer = cfg, nets, optimizer
        self.weights = LossWeights(cfg.clip_coef, cfg.ent_coef, cfg.distill_weight, cfg.smooth_weight)
        self.slices = minibatch_slices(cfg.batch_size, cfg.minibatch_size)
        self.compiled_epoch = CompiledEpoch(nets, optimizer, self.weights, cfg.max_grad_norm, self.slices) \
            if cfg.compile else None
        self.compile_checked = False  # the compiled epoch ran once: later errors are real ones

    def __call__(self, rollout: RolloutBatch) -> dict[str, float]:
        torch = _torch()
        cfg = self.cfg
        adv, ret = compute_gae(rollout.rewards, rollout.values, rollout.dones, rollout.next_values, cfg.gamma,
                               cfg.gae_lambda)
        batch = update_batch(rollout, adv, ret)
        parts: list = []  # per minibatch: the LOSS_NAMES values
        for _ in range(cfg.update_epochs):
            parts.extend(self._epoch(torch.from_numpy(np.random.permutation(cfg.batch_size)), batch))
        stats = dict(zip(LOSS_NAMES, (torch.stack(parts).double().sum(0) / len(parts)).tolist()))
        var_y = float(np.var(ret))
        residual = ret.reshape(-1) - rollout.values.reshape(-1).astype(np.float64)
        stats["explained_variance"] = float("nan") if var_y == 0 else 1.0 - float(np.var(residual)) / var_y
        return stats

    def _epoch(self, permutation, batch: UpdateBatch) -> list:
        if self.compiled_epoch is not None:
            try:
                stats = self.compiled_epoch(permutation, batch)
                self.compile_checked = True
                return list(stats)
            except Exception as err:  # noqa: BLE001 - any compiler failure: the eager update is the same maths
                if self.compile_checked:
                    raise  # it compiled and ran before: a real error, not the compiler's
                print(f"rfppo-train: torch.compile is unusable here ({type(err).__name__}: "
                      f"{str(err).splitlines()[0] if str(err) else ''}); using the eager update", file=sys.stderr)
                self.compiled_epoch = None
        return run_epoch(self._eager_minibatch, None, batch, permutation, self.slices)[1]

    def _eager_minibatch(self, state, k: int, mb: UpdateBatch):
        """Autograd into the networks' flat gradient, clipping, one Adam step, all in place."""
        nets = self.nets
        mean, value = nets.forward(mb.obs)
        next_mean = nets.forward(mb.next_obs)[0] if self.weights.smooth_weight > 0 else None
        loss, stats = ppo_loss(mean, value, nets.log_std, mb, self.weights, next_mean)
        nets.zero_grad()
        loss.backward()
        self.optimizer.clip_gradients(self.cfg.max_grad_norm)
        self.optimizer.step()
        return state, stats


class CompiledEpoch:
    """One epoch of the update -- run_epoch over the minibatches: forward, ppo_loss, gradients,
    clipping, Adam -- as one pure function of the flat parameters, compiled by torch.compile
    (TorchInductor with its C++ wrapper: fused C++ kernels and the matrix products called from C++,
    one Python call per epoch instead of ~100 small ones per minibatch). The first call compiles
    (about 30 s on the project VM, a few s from the on-disk cache); should the compiler be unusable
    here, PPOUpdate falls back to the eager update."""

    def __init__(self, nets: ActorCritic, optimizer: FlatAdam, weights: LossWeights, max_grad_norm: float,
                 slices: list[tuple[int, int]]):
        torch = _torch()
        self.nets, self.optimizer, self.weights = nets, optimizer, weights
        self.max_grad_norm, self.slices = float(max_grad_norm), slices
        self._compiled = torch.compile(self._epoch, dynamic=False, options={"cpp_wrapper": True})
        self._step_count = torch.zeros(())  # Adam's step as a tensor: a new value does not recompile

    def _loss(self, params, mb: UpdateBatch):
        mean, value = self.nets.forward(mb.obs, params)
        next_mean = self.nets.forward(mb.next_obs, params)[0] if self.weights.smooth_weight > 0 else None
        return ppo_loss(mean, value, params["log_std"], mb, self.weights, next_mean)

    def _minibatch(self, state, k: int, mb: UpdateBatch):
        torch = _torch()
        flat, m, v, step, learning_rates = state
        # gradients per parameter, then one concatenation (a gradient taken through the flat
        # vector's slices compiles into masked selects over every entry, far slower)
        grads, stats = torch.func.grad(self._loss, has_aux=True)(self.nets.unflatten(flat), mb)
        grad = torch.cat([grads[name].reshape(-1) for name in self.nets.shapes])
        grad, _ = clip_by_network(grad, self.nets.actor_mask, self.nets.critic_mask, self.max_grad_norm)
        opt = self.optimizer
        flat, m, v = adam_step(flat, grad, m, v, step + k, learning_rates, opt.beta1, opt.beta2, opt.eps)
        return (flat, m, v, step, learning_rates), stats

    def _epoch(self, flat, m, v, step, learning_rates, permutation, batch: UpdateBatch):
        torch = _torch()
        (flat, m, v, _, _), stats = run_epoch(self._minibatch, (flat, m, v, step, learning_rates), batch, permutation,
                                              self.slices)
        return flat, m, v, torch.stack(stats)

    def __call__(self, permutation, batch: UpdateBatch):
        """Runs the epoch and updates the networks and the optimiser in place; returns the stats,
        one row per minibatch."""
        torch = _torch()
        opt = self.optimizer
        self._step_count.fill_(opt.steps + 1)
        flat, m, v, stats = self._compiled(self.nets.flat.detach(), opt.m, opt.v, self._step_count, opt.learning_rates(),
                                           permutation, batch)
        with torch.no_grad():
            self.nets.flat.copy_(flat)
        opt.m, opt.v, opt.steps = m, v, opt.steps + len(self.slices)
        return stats
