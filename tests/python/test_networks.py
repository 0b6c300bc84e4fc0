"""The stacked actor-critic and the flat Adam against plain torch.nn / torch.optim."""

import math

import numpy as np
import pytest
import torch

from rfppo.train.networks import ActorCritic
from rfppo.train.optimiser import FlatAdam


def reference_nets(nets: ActorCritic):
    """torch.nn.Sequential copies of the two networks, loaded from the state dicts."""
    def stack(out_dim):
        d, h = nets.obs_dim, nets.hidden
        return torch.nn.Sequential(torch.nn.Linear(d, h), torch.nn.ReLU(), torch.nn.Linear(h, h), torch.nn.ReLU(),
                                   torch.nn.Linear(h, h), torch.nn.ReLU(), torch.nn.Linear(h, out_dim))
    actor, critic = stack(nets.act_dim), stack(1)
    a_state = nets.actor_state_dict()
    actor.load_state_dict({k[len("body."):]: v for k, v in a_state.items() if k.startswith("body.")})
    critic.load_state_dict(nets.critic_state_dict())
    log_std = torch.nn.Parameter(a_state["log_std"].clone())
    return actor, critic, log_std


def loss_of(mean, value, log_std, act, ret):
    logp = (-0.5 * ((act - mean) / log_std.exp()) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
    return -(logp * torch.linspace(-1, 1, len(logp))).mean() + 0.5 * ((value - ret) ** 2).mean()


@pytest.fixture()
def setup():
    torch.manual_seed(3)
    nets = ActorCritic(obs_dim=7, act_dim=3, hidden=16, init_log_std=-0.7)
    with torch.no_grad():  # move away from the tiny actor output init so every weight matters
        nets.flat.add_(0.05 * torch.randn(nets.size))
    obs, act, ret = torch.randn(32, 7), torch.randn(32, 3), torch.randn(32)
    return nets, obs, act, ret


def test_forward_matches_linear_stacks_and_the_cpp_policy(setup):
    nets, obs, *_ = setup
    actor, critic, _ = reference_nets(nets)
    mean, value = nets.forward(obs)
    torch.testing.assert_close(mean, torch.tanh(actor(obs)))
    torch.testing.assert_close(value, critic(obs)[:, 0])
    # the C++ policy the rollouts sample from and PolicyController flies: the same networks
    policy = nets.gaussian_policy()
    np.testing.assert_allclose(policy.mean(obs.numpy()), mean.detach().numpy(), atol=1e-5)
    np.testing.assert_allclose(policy.value(obs.numpy()), value.detach().numpy(), atol=1e-5)
    noise = np.random.default_rng(0).standard_normal((32, 3)).astype(np.float32)
    raw, logp, v = policy.sample(obs.numpy(), noise)
    std = np.exp(nets.log_std.detach().numpy())
    np.testing.assert_allclose(raw, mean.detach().numpy() + std * noise, atol=1e-5)
    dist = torch.distributions.Normal(mean, nets.log_std.exp())
    np.testing.assert_allclose(logp, dist.log_prob(torch.from_numpy(raw)).sum(-1).detach().numpy(), atol=1e-4)
    np.testing.assert_allclose(v, value.detach().numpy(), atol=1e-5)


def test_gradients_clipping_and_adam_match_torch(setup):
    nets, obs, act, ret = setup
    actor, critic, log_std = reference_nets(nets)
    ref_params = list(actor.parameters()) + [log_std] + list(critic.parameters())
    ref_opt = torch.optim.Adam([{"params": list(actor.parameters()) + [log_std], "lr": 1e-2},
                                {"params": list(critic.parameters()), "lr": 3e-2}], eps=1e-5)
    opt = FlatAdam(nets, 1e-2, 3e-2, eps=1e-5)
    for _ in range(3):
        nets.zero_grad()
        mean, value = nets.forward(obs)
        loss_of(mean, value, nets.log_std, act, ret).backward()
        ref_opt.zero_grad()
        loss_of(torch.tanh(actor(obs)), critic(obs)[:, 0], log_std, act, ret).backward()
        # gradients equal, in the state-dict layout
        grads = ActorCritic(7, 3, 16, 0.0)
        grads.flat.copy_(nets.flat_grad)
        ref_grads = {f"body.{k}": p.grad for k, p in actor.named_parameters()} | {"log_std": log_std.grad}
        for k, g in grads.actor_state_dict().items():
            torch.testing.assert_close(g, ref_grads[k], rtol=1e-4, atol=1e-6)
        for k, p in critic.named_parameters():
            torch.testing.assert_close(grads.critic_state_dict()[k], p.grad, rtol=1e-4, atol=1e-6)
        # per-network clipping to 0.1
        na, nc = opt.clip_gradients(0.1)
        ra = torch.nn.utils.clip_grad_norm_(list(actor.parameters()) + [log_std], 0.1)
        rc = torch.nn.utils.clip_grad_norm_(critic.parameters(), 0.1)
        assert na == pytest.approx(float(ra), rel=1e-4) and nc == pytest.approx(float(rc), rel=1e-4)
        opt.step()
        ref_opt.step()
    after = ActorCritic(7, 3, 16, 0.0)
    after.load_state_dicts(nets.actor_state_dict(), nets.critic_state_dict())
    a2, c2, ls2 = reference_nets(after)
    for p, q in zip(list(a2.parameters()) + [ls2] + list(c2.parameters()), ref_params):
        torch.testing.assert_close(p, q, rtol=1e-4, atol=1e-6)


def test_load_refuses_wrong_shapes_and_missing_weights(setup):
    nets, *_ = setup
    other = ActorCritic(obs_dim=7, act_dim=3, hidden=8, init_log_std=0.0)
    with pytest.raises(ValueError, match="shape"):
        nets.load_state_dicts(other.actor_state_dict(), other.critic_state_dict())
    critic = nets.critic_state_dict()
    del critic["2.bias"]
    with pytest.raises(ValueError, match="missing critic weight '2.bias'"):
        nets.load_state_dicts(nets.actor_state_dict(), critic)
    with pytest.raises(ValueError, match="moments"):
        FlatAdam(nets, 1e-3, 1e-3).load_state_dict(FlatAdam(other, 1e-3, 1e-3).state_dict())
