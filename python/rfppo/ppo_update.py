"""One PPO update (paper II.A.2, CleanRL's recipe): advantages by GAE, then minibatch epochs of
the clipped surrogate, the critic's MSE and gradient clipping, eager or compiled into one graph
per epoch (rfppo.networks.CompiledEpoch; the same maths)."""

from __future__ import annotations

import sys

import numpy as np

from rfppo.networks import ActorCritic, CompiledEpoch, FlatAdam, minibatch_slices, ppo_loss

LOSS_NAMES = ("policy_loss", "value_loss", "entropy", "approx_kl", "clipfrac", "distill_loss", "smooth_loss")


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
    (not after the last step, whose next observation the buffers do not hold, nor where the
    episode ended)."""
    next_obs = np.empty_like(obs, dtype=np.float32)
    next_obs[:-1], next_obs[-1] = obs[1:], obs[-1]
    mask = np.zeros(dones.shape, np.float32)
    mask[:-1] = 1.0 - np.asarray(dones[:-1], np.float32)
    return next_obs, mask


class PPOUpdate:
    """The update of a trainer's networks from one rollout's buffers; returns the mean losses."""

    def __init__(self, cfg, nets: ActorCritic, optimizer: FlatAdam):
        self.cfg, self.nets, self.optimizer = cfg, nets, optimizer
        self.compiled_epoch = (CompiledEpoch(nets, optimizer, cfg.clip_coef, cfg.ent_coef, cfg.max_grad_norm,
                                             cfg.batch_size, cfg.minibatch_size, cfg.distill_weight, cfg.smooth_weight)
                               if cfg.compile else None)
        self.compile_checked = False  # the compiled epoch ran once: later errors are real ones

    def __call__(self, obs, actions, log_probs, rewards, dones, values, next_value, teacher_actions,
                 teacher_mask) -> dict[str, float]:
        """teacher_actions [T, N, A] / teacher_mask [T, N]: filter distillation's targets (docs/model.md 6.6)."""
        import torch

        cfg = self.cfg
        adv, ret = compute_gae(rewards, values, dones, next_value, cfg.gamma, cfg.gae_lambda)
        batch = (torch.from_numpy(obs.reshape(cfg.batch_size, -1)), torch.from_numpy(actions.reshape(cfg.batch_size, -1)),
                 torch.from_numpy(log_probs.reshape(-1)), torch.from_numpy(adv.reshape(-1).astype(np.float32)),
                 torch.from_numpy(ret.reshape(-1).astype(np.float32)))
        batch += (torch.from_numpy(np.ascontiguousarray(teacher_actions, np.float32).reshape(cfg.batch_size, -1)),
                  torch.from_numpy(np.ascontiguousarray(teacher_mask, np.float32).reshape(-1)))
        next_obs, smooth_mask = next_observations(obs, dones)
        batch += (torch.from_numpy(next_obs.reshape(cfg.batch_size, -1)), torch.from_numpy(smooth_mask.reshape(-1)))
        parts: list = []  # per minibatch: the LOSS_NAMES values
        for _ in range(cfg.update_epochs):
            perm = torch.from_numpy(np.random.permutation(cfg.batch_size))
            parts.extend(self._epoch(perm, *batch))
        sums = torch.stack(parts).double().sum(0)
        stats = dict(zip(LOSS_NAMES, (sums / len(parts)).tolist()))
        var_y = float(np.var(ret))
        stats["explained_variance"] = (float("nan") if var_y == 0 else
                                       1.0 - float(np.var(ret.reshape(-1) - values.reshape(-1).astype(np.float64))) / var_y)
        return stats

    def _epoch(self, perm, obs, actions, old_log_probs, advantages, returns, teacher_actions, teacher_mask, next_obs,
               smooth_mask) -> list:
        """One epoch over a shuffled batch (minibatch k: rows perm[k*mbs:(k+1)*mbs]); the stats
        of each minibatch (see networks.ppo_loss)."""
        if self.compiled_epoch is not None:
            try:
                stats = self.compiled_epoch(perm, obs, actions, old_log_probs, advantages, returns, teacher_actions,
                                            teacher_mask, next_obs, smooth_mask)
                self.compile_checked = True
                return list(stats)
            except Exception as err:  # noqa: BLE001 - any compiler failure: the eager update is the same maths
                if self.compile_checked:
                    raise  # it compiled and ran before: a real error, not the compiler's
                print(f"rfppo-train: torch.compile is unusable here ({type(err).__name__}: "
                      f"{str(err).splitlines()[0] if str(err) else ''}); using the eager update", file=sys.stderr)
                self.compiled_epoch = None
        cfg, nets = self.cfg, self.nets
        # one gather per buffer, then the minibatches are contiguous views
        e_obs, e_act, e_logp, e_adv, e_ret, e_teach, e_mask, e_next, e_smooth = (
            b[perm] for b in (obs, actions, old_log_probs, advantages, returns, teacher_actions, teacher_mask, next_obs,
                              smooth_mask))
        out = []
        for start, end in minibatch_slices(cfg.batch_size, cfg.minibatch_size):
            sl = slice(start, end)
            mean, value = nets.forward(e_obs[sl])
            next_mean = nets.forward(e_next[sl])[0] if cfg.smooth_weight > 0 else None
            loss, stats = ppo_loss(mean, value, nets.log_std, e_act[sl], e_logp[sl], e_adv[sl], e_ret[sl], e_teach[sl],
                                   e_mask[sl], cfg.clip_coef, cfg.ent_coef, cfg.distill_weight, next_mean=next_mean,
                                   smooth_mask=e_smooth[sl], smooth_coef=cfg.smooth_weight)
            nets.zero_grad()
            loss.backward()
            nets.clip_grad_norms(cfg.max_grad_norm)
            self.optimizer.step()
            out.append(stats)
        return out
