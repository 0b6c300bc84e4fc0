"""The PPO actor and critic, stored side by side for speed.

Paper, section II.A.2: each network has 4 fully connected layers with ReLU between them; the
actor's output goes through tanh. Both networks here have the same hidden width, so their
layers are stacked: the first layer is one ``[obs, 2 hidden]`` matrix (actor columns first),
the next three are ``[2, ., .]`` batches (index 0 the actor, 1 the critic) multiplied with one
``baddbmm`` each. Every parameter is a view into one flat tensor and every gradient a view
into one flat gradient, so clipping and Adam are a handful of tensor operations on two flat
vectors instead of one small kernel per parameter. For tiny networks on a CPU that per-call
overhead, not arithmetic, is what a PPO update costs.

The math is unchanged: ``tests/python/test_train.py`` checks the stacked forward, its
gradients and the Adam step against ``torch.nn.Linear`` stacks and ``torch.optim.Adam``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def _torch():
    import torch

    return torch


class ActorCritic:
    """Actor (Gaussian mean through tanh, state-independent log std) and critic in one flat tensor."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: int, init_log_std: float):
        torch = _torch()
        self.obs_dim, self.act_dim, self.hidden = int(obs_dim), int(act_dim), int(hidden)
        d, h, a = self.obs_dim, self.hidden, self.act_dim
        self.shapes: dict[str, tuple[int, ...]] = {
            "w0": (d, 2 * h), "b0": (2 * h,), "w1": (2, h, h), "b1": (2, 1, h), "w2": (2, h, h), "b2": (2, 1, h),
            "w3": (2, h, a), "b3": (2, 1, a), "log_std": (a,)}
        self.size = sum(math.prod(s) for s in self.shapes.values())
        self.flat = torch.zeros(self.size)
        self.flat_grad = torch.zeros(self.size)
        self.params: dict[str, Any] = {}
        self._slices: dict[str, slice] = {}
        offset = 0
        for name, shape in self.shapes.items():
            n = math.prod(shape)
            self._slices[name] = slice(offset, offset + n)
            p = self.flat[offset:offset + n].view(shape).detach().requires_grad_(True)
            p.grad = self.flat_grad[offset:offset + n].view(shape)  # backward accumulates in place
            self.params[name] = p
            offset += n
        # 1 where a parameter belongs to the actor, 0 for the critic (per-network clipping and rates)
        owner = torch.zeros(self.size)
        view = {name: owner[self._slices[name]].view(shape) for name, shape in self.shapes.items()}
        view["w0"][:, :h] = 1.0
        view["b0"][:h] = 1.0
        for name in ("w1", "b1", "w2", "b2", "w3", "b3"):
            view[name][0] = 1.0
        view["log_std"][:] = 1.0
        self.actor_mask = owner
        self.critic_mask = 1.0 - owner
        self._init(init_log_std)

    # -- initialisation (orthogonal, as CleanRL / SB3 do for PPO; tiny actor output layer so
    #    the first actions stay near 0, which the rfppo env maps to the IFDS baseline)
    def _init(self, init_log_std: float) -> None:
        torch = _torch()
        h = self.hidden
        with torch.no_grad():
            self.flat.zero_()
            p = self.params
            for net, out_gain in ((0, 0.01), (1, 1.0)):
                cols = slice(net * h, (net + 1) * h)
                p["w0"][:, cols] = self._orthogonal(h, self.obs_dim, math.sqrt(2)).T
                for name in ("w1", "w2"):
                    p[name][net] = self._orthogonal(h, h, math.sqrt(2)).T
                out_dim = self.act_dim if net == 0 else 1
                p["w3"][net, :, :out_dim] = self._orthogonal(out_dim, h, out_gain).T
            p["log_std"].fill_(float(init_log_std))

    @staticmethod
    def _orthogonal(rows: int, cols: int, gain: float):
        torch = _torch()
        w = torch.empty(rows, cols)
        torch.nn.init.orthogonal_(w, gain)
        return w

    # -- torch forward (with autograd) for the update
    def forward(self, obs, params: dict[str, Any] | None = None):
        """(tanh mean [B, act], value [B]) for normalised observations [B, obs]; `params`
        (views of another flat vector, see unflatten) instead of this object's own."""
        torch = _torch()
        p = self.params if params is None else params
        x = torch.relu(torch.addmm(p["b0"], obs, p["w0"])).view(-1, 2, self.hidden).transpose(0, 1)
        x = torch.relu(torch.baddbmm(p["b1"], x, p["w1"]))
        x = torch.relu(torch.baddbmm(p["b2"], x, p["w2"]))
        out = torch.baddbmm(p["b3"], x, p["w3"])
        return torch.tanh(out[0]), out[1, :, 0]

    def unflatten(self, flat) -> dict[str, Any]:
        """The parameters as views of a flat vector laid out like self.flat."""
        return {name: flat[self._slices[name]].view(shape) for name, shape in self.shapes.items()}

    @property
    def log_std(self):
        return self.params["log_std"]

    def zero_grad(self) -> None:
        self.flat_grad.zero_()

    def clip_grad_norms(self, max_norm: float) -> tuple[float, float]:
        """Scale the actor's and the critic's gradients each to an L2 norm <= max_norm."""
        clipped, norms = clip_by_network(self.flat_grad, self.actor_mask, self.critic_mask, max_norm)
        self.flat_grad.copy_(clipped)
        return float(norms[0]), float(norms[1])

    # -- the C++ policy (rfppo/gaussian_policy.hpp) for rollouts and deterministic actions
    def gaussian_policy(self, with_critic: bool = True):
        """A snapshot of the weights as the C++ GaussianPolicy every rollout samples from."""
        from rfppo import _core

        actor, critic = self.numpy_layers()
        return _core.GaussianPolicy(actor, critic if with_critic else [], self.log_std.detach().numpy(), self.obs_dim)

    def numpy_layers(self) -> tuple[list[tuple[np.ndarray, np.ndarray]], list[tuple[np.ndarray, np.ndarray]]]:
        """(actor layers, critic layers), each [(W [in, out], b)] in float32 with x @ W + b; the
        actor's last layer gives the pre-tanh means, the critic's the value."""
        return tuple([(w.detach().numpy(), b.detach().numpy()) for w, b in self._net_layers(net, out_dim)]
                     for net, out_dim in ((0, self.act_dim), (1, 1)))

    def _net_layers(self, net: int, out_dim: int) -> list[tuple[Any, Any]]:
        """Network `net`'s (W [in, out], b) per layer: views into the stacked parameters."""
        h, p = self.hidden, self.params
        cols = slice(net * h, (net + 1) * h)
        return [(p["w0"][:, cols], p["b0"][cols]), (p["w1"][net], p["b1"][net, 0]),
                (p["w2"][net], p["b2"][net, 0]), (p["w3"][net, :, :out_dim], p["b3"][net, 0, :out_dim])]

    # -- state dicts in torch.nn.Linear layout ([out, in] weights), one per network
    def actor_state_dict(self) -> dict[str, Any]:
        return self._net_state(0, prefix="body.", out_dim=self.act_dim) | {"log_std": self.params["log_std"].detach().clone()}

    def critic_state_dict(self) -> dict[str, Any]:
        return self._net_state(1, prefix="", out_dim=1)

    def _net_state(self, net: int, prefix: str, out_dim: int) -> dict[str, Any]:
        out = {}
        for k, (w, b) in enumerate(self._net_layers(net, out_dim)):
            out[f"{prefix}{2 * k}.weight"] = w.T.detach().clone().contiguous()
            out[f"{prefix}{2 * k}.bias"] = b.detach().clone().contiguous()
        return out

    def load_state_dicts(self, actor: dict[str, Any], critic: dict[str, Any]) -> None:
        """Inverse of actor_state_dict / critic_state_dict; refuses missing keys or wrong shapes."""
        torch = _torch()
        h, p = self.hidden, self.params
        expected = {**{("a", k): v.shape for k, v in self.actor_state_dict().items()},
                    **{("c", k): v.shape for k, v in self.critic_state_dict().items()}}
        given = {**{("a", k): v for k, v in actor.items()}, **{("c", k): v for k, v in critic.items()}}
        for key, shape in expected.items():
            if key not in given:
                raise ValueError(f"missing {'actor' if key[0] == 'a' else 'critic'} weight '{key[1]}'")
            if tuple(given[key].shape) != tuple(shape):
                raise ValueError(f"{'actor' if key[0] == 'a' else 'critic'} weight '{key[1]}' has shape "
                                 f"{tuple(given[key].shape)}, the networks need {tuple(shape)}")
        with torch.no_grad():
            self.flat.zero_()
            for net, (prefix, src, out_dim) in enumerate((("body.", actor, self.act_dim), ("", critic, 1))):
                cols = slice(net * h, (net + 1) * h)
                p["w0"][:, cols] = src[f"{prefix}0.weight"].T
                p["b0"][cols] = src[f"{prefix}0.bias"]
                for k, name in ((1, "1"), (2, "2")):
                    p["w" + name][net] = src[f"{prefix}{2 * k}.weight"].T
                    p["b" + name][net, 0] = src[f"{prefix}{2 * k}.bias"]
                p["w3"][net, :, :out_dim] = src[f"{prefix}6.weight"].T
                p["b3"][net, 0, :out_dim] = src[f"{prefix}6.bias"]
            p["log_std"].copy_(actor["log_std"])


class FlatAdam:
    """Adam (Kingma & Ba; torch.optim.Adam's update with bias correction) on one flat tensor,
    with one learning rate for the actor's entries and one for the critic's."""

    def __init__(self, nets: ActorCritic, lr_actor: float, lr_critic: float, betas=(0.9, 0.999), eps: float = 1e-5):
        torch = _torch()
        self.nets = nets
        self.lr_actor, self.lr_critic = float(lr_actor), float(lr_critic)
        self.beta1, self.beta2 = float(betas[0]), float(betas[1])
        self.eps = float(eps)
        self.m = torch.zeros(nets.size)
        self.v = torch.zeros(nets.size)
        self.steps = 0

    def set_learning_rates(self, lr_actor: float, lr_critic: float) -> None:
        self.lr_actor, self.lr_critic = float(lr_actor), float(lr_critic)

    def learning_rates(self):
        """Per-entry learning rates (the actor's on its entries, the critic's on the others),
        rebuilt only when a rate changed."""
        key = (self.lr_actor, self.lr_critic)
        if getattr(self, "_rates_key", None) != key:
            self._rates = self.nets.actor_mask * self.lr_actor + self.nets.critic_mask * self.lr_critic
            self._rates_key = key
        return self._rates

    def step(self) -> None:
        torch = _torch()
        self.steps += 1
        with torch.no_grad():
            flat, self.m, self.v = adam_step(self.nets.flat, self.nets.flat_grad, self.m, self.v, self.steps,
                                             self.learning_rates(), self.beta1, self.beta2, self.eps)
            self.nets.flat.copy_(flat)

    def state_dict(self) -> dict[str, Any]:
        return {"m": self.m.clone(), "v": self.v.clone(), "steps": self.steps, "betas": [self.beta1, self.beta2],
                "eps": self.eps}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        try:
            m, v, steps = state["m"], state["v"], int(state["steps"])
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"optimiser state is incomplete ({err})") from None
        if tuple(m.shape) != (self.nets.size,) or tuple(v.shape) != (self.nets.size,):
            raise ValueError(f"optimiser state holds {tuple(m.shape)} moments, the networks have {self.nets.size} "
                             "parameters")
        self.m.copy_(m)
        self.v.copy_(v)
        self.steps = steps


# ---------------------------------------------------------------------- the update's maths
# One definition each, used by the eager update (autograd on the flat parameters, in place)
# and by CompiledEpoch (the same functions traced into one graph).


def minibatch_slices(batch_size: int, minibatch_size: int) -> list[tuple[int, int]]:
    """The (start, end) rows of an epoch's minibatches (the last one may be shorter)."""
    return [(start, min(start + minibatch_size, batch_size)) for start in range(0, batch_size, minibatch_size)]


def ppo_loss(mean, value, log_std, actions, old_log_probs, advantages, returns, teacher_actions, teacher_mask,
             clip_coef: float, ent_coef: float, distill_coef: float, *, next_mean=None, smooth_mask=None,
             smooth_coef: float = 0.0):
    """(loss, stats) of one minibatch: clipped surrogate (paper II.A.2) with advantages
    normalised over the minibatch, MSE value loss, minus the entropy bonus. stats: policy
    loss, value loss, entropy, approximate KL, clip fraction, distillation loss, smoothness loss.

    Filter distillation (docs/model.md 6.6): on the rows where teacher_mask is 1 the safety filter
    flew another field than the sampled action; the actor's mean is pulled toward it by
    distill_coef times the squared distance, averaged over those rows (0 where there are none).

    Temporal smoothness (docs/model.md 6.8; CAPS, Mysore et al., ICRA 2021): next_mean is the
    actor's mean at each row's next observation (same episode where smooth_mask is 1); the loss
    adds smooth_coef times their squared distance, averaged over those rows."""
    torch = _torch()
    half_log_2pi = 0.5 * math.log(2 * math.pi)
    logp = (-0.5 * ((actions - mean) * torch.exp(-log_std)) ** 2).sum(-1) - (log_std.sum() + mean.shape[-1] * half_log_2pi)
    log_ratio = logp - old_log_probs
    ratio = log_ratio.exp()
    a = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    pg_loss = torch.max(-a * ratio, -a * ratio.clamp(1 - clip_coef, 1 + clip_coef)).mean()
    entropy = (0.5 + half_log_2pi + log_std).sum()
    v_loss = 0.5 * ((value - returns) ** 2).mean()
    distill = masked_squared_distance(mean, teacher_actions, teacher_mask)
    smooth = (masked_squared_distance(mean, next_mean, smooth_mask) if next_mean is not None
              else torch.zeros((), dtype=mean.dtype))
    with torch.no_grad():
        stats = torch.stack((pg_loss, v_loss, entropy, ((ratio - 1) - log_ratio).mean(),
                             ((ratio - 1).abs() > clip_coef).float().mean(), distill, smooth))
    return pg_loss - ent_coef * entropy + v_loss + distill_coef * distill + smooth_coef * smooth, stats


def masked_squared_distance(x, target, mask):
    """The mean over rows with mask 1 of ||x - target||^2 (0 without such rows): filter
    distillation's and temporal smoothness's term."""
    return (mask * ((x - target) ** 2).sum(-1)).sum() / mask.sum().clamp(min=1.0)


def clip_by_network(grad, actor_mask, critic_mask, max_norm: float):
    """(grad with the actor's and the critic's parts each scaled to L2 norm <= max_norm, the two norms)."""
    torch = _torch()
    g2 = grad * grad
    norms = torch.stack((torch.dot(g2, actor_mask), torch.dot(g2, critic_mask))).sqrt()
    scale = (max_norm / (norms + 1e-6)).clamp(max=1.0)
    return grad * (actor_mask * scale[0] + critic_mask * scale[1]), norms


def adam_step(flat, grad, m, v, step, learning_rates, beta1: float, beta2: float, eps: float):
    """(new flat, m, v): torch.optim.Adam's update with bias correction; `step` counts from 1."""
    m = m.lerp(grad, 1.0 - beta1)
    v = v * beta2 + (1.0 - beta2) * grad * grad
    denom = (v / (1.0 - beta2 ** step)).sqrt() + eps
    return flat - (learning_rates / (1.0 - beta1 ** step)) * m / denom, m, v


class CompiledEpoch:
    """One epoch of the PPO update — every minibatch of a shuffled batch in turn: gather,
    forward, ppo_loss, gradients, clipping, Adam — as one pure function of the flat parameters,
    compiled by torch.compile (TorchInductor with its C++ wrapper: fused C++ kernels and the
    matrix products called from C++, one Python call per epoch instead of ~100 small ones per
    minibatch). Same maths as the eager update; the first call compiles (about 30 s on the project
    VM, a few s from the on-disk cache) and, should the compiler be unusable here, the caller
    falls back to the eager update."""

    def __init__(self, nets: ActorCritic, optimizer: FlatAdam, clip_coef: float, ent_coef: float,
                 max_grad_norm: float, batch_size: int, minibatch_size: int, distill_coef: float = 0.0,
                 smooth_coef: float = 0.0):
        torch = _torch()
        self.nets, self.optimizer = nets, optimizer
        self.clip_coef, self.ent_coef, self.max_grad_norm = float(clip_coef), float(ent_coef), float(max_grad_norm)
        self.distill_coef, self.smooth_coef = float(distill_coef), float(smooth_coef)
        self.slices = minibatch_slices(batch_size, minibatch_size)
        self._compiled = torch.compile(self._epoch, dynamic=False, options={"cpp_wrapper": True})
        self._step_count = torch.zeros(())  # Adam's step as a tensor: a new value does not recompile

    def _loss(self, params, obs, actions, old_log_probs, advantages, returns, teacher_actions, teacher_mask,
              next_obs, smooth_mask):
        mean, value = self.nets.forward(obs, params)
        next_mean = self.nets.forward(next_obs, params)[0] if self.smooth_coef > 0 else None
        return ppo_loss(mean, value, params["log_std"], actions, old_log_probs, advantages, returns, teacher_actions,
                        teacher_mask, self.clip_coef, self.ent_coef, self.distill_coef, next_mean=next_mean,
                        smooth_mask=smooth_mask, smooth_coef=self.smooth_coef)

    def _minibatch(self, flat, m, v, step, learning_rates, obs, actions, old_log_probs, advantages, returns,
                   teacher_actions, teacher_mask, next_obs, smooth_mask):
        torch = _torch()
        # gradients per parameter, then one concatenation (a gradient taken through the flat
        # vector's slices compiles into masked selects over every entry, far slower)
        grads, stats = torch.func.grad(self._loss, has_aux=True)(self.nets.unflatten(flat), obs, actions,
                                                                 old_log_probs, advantages, returns, teacher_actions,
                                                                 teacher_mask, next_obs, smooth_mask)
        grad = torch.cat([grads[name].reshape(-1) for name in self.nets.shapes])
        grad, _ = clip_by_network(grad, self.nets.actor_mask, self.nets.critic_mask, self.max_grad_norm)
        opt = self.optimizer
        flat, m, v = adam_step(flat, grad, m, v, step, learning_rates, opt.beta1, opt.beta2, opt.eps)
        return flat, m, v, stats

    def _epoch(self, flat, m, v, step, learning_rates, permutation, obs, actions, old_log_probs, advantages, returns,
               teacher_actions, teacher_mask, next_obs, smooth_mask):
        torch = _torch()
        stats = []
        for k, (start, end) in enumerate(self.slices):
            idx = permutation[start:end]
            flat, m, v, s = self._minibatch(flat, m, v, step + k, learning_rates, obs[idx], actions[idx],
                                            old_log_probs[idx], advantages[idx], returns[idx], teacher_actions[idx],
                                            teacher_mask[idx], next_obs[idx], smooth_mask[idx])
            stats.append(s)
        return flat, m, v, torch.stack(stats)

    def __call__(self, permutation, obs, actions, old_log_probs, advantages, returns, teacher_actions, teacher_mask,
                 next_obs, smooth_mask):
        """Runs the epoch's minibatches (rows `permutation[start:end]` each) and updates the
        networks and the optimiser in place; returns the stats, one row per minibatch."""
        torch = _torch()
        opt = self.optimizer
        self._step_count.fill_(opt.steps + 1)
        flat, m, v, stats = self._compiled(self.nets.flat.detach(), opt.m, opt.v, self._step_count, opt.learning_rates(),
                                           permutation, obs, actions, old_log_probs, advantages, returns,
                                           teacher_actions, teacher_mask, next_obs, smooth_mask)
        with torch.no_grad():
            self.nets.flat.copy_(flat)
        opt.m, opt.v, opt.steps = m, v, opt.steps + len(self.slices)
        return stats
