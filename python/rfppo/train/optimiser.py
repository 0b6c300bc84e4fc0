"""The optimiser of the stacked actor-critic (rfppo.train.networks): Adam on one flat tensor, with
one learning rate for the actor's entries and one for the critic's, and gradient clipping per
network. The functions are pure (the compiled update traces them); FlatAdam keeps the state."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rfppo.train.networks import ActorCritic


def _torch():
    import torch

    return torch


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

    def clip_gradients(self, max_norm: float) -> tuple[float, float]:
        """Scales the networks' accumulated gradient, the actor's and the critic's parts each to an
        L2 norm <= max_norm; returns the two norms before."""
        nets = self.nets
        clipped, norms = clip_by_network(nets.flat_grad, nets.actor_mask, nets.critic_mask, max_norm)
        nets.flat_grad.copy_(clipped)
        return float(norms[0]), float(norms[1])

    def step(self) -> None:
        """One Adam step from the networks' accumulated gradient (nets.flat_grad)."""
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
