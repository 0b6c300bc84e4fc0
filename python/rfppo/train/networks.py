"""The PPO actor and critic, stored side by side for speed.

Paper, section II.A.2: each network has 4 fully connected layers with ReLU between them; the
actor's output goes through tanh. Both networks here have the same hidden width, so their
layers are stacked: the first layer is one ``[obs, 2 hidden]`` matrix (actor columns first),
the next three are ``[2, ., .]`` batches (index 0 the actor, 1 the critic) multiplied with one
``baddbmm`` each. Every parameter is a view into one flat tensor and every gradient a view
into one flat gradient, so clipping and Adam are a handful of tensor operations on two flat
vectors instead of one small kernel per parameter. For tiny networks on a CPU that per-call
overhead, not arithmetic, is what a PPO update costs.

The math is unchanged: ``tests/python/test_networks.py`` checks the stacked forward, its
gradients and the Adam step (rfppo.train.optimiser) against ``torch.nn.Linear`` stacks and
``torch.optim.Adam``; the loss and the update are in rfppo.train.ppo.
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
