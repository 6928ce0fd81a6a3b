"""The MPO actor update (E-step weights, decoupled M-step with dual variables) and the
Expected-SARSA critic update.

Notation (Abdolmaleki et al. 2018, "Maximum a Posteriori Policy Optimisation", and the
decoupled, per-dimension constraints of TonicRL's MPO updater):

* E-step: for N actions ``a_j ~ pi_target(.|s)`` with target-critic values ``Q_j``, the
  non-parametric improved policy has weights ``q_j = softmax_j(Q_j / eta)``. The temperature
  ``eta`` minimises the dual ``eta * (epsilon + mean_s log mean_j exp(Q_j / eta))``, whose
  gradient is ``epsilon - KL(q || uniform)``: eta grows when the weights are too peaked.
* Action penalty: a second objective ``-|| a - clip(a, -1, 1) ||`` with its own temperature
  and bound adds its weights to ``q`` (MO-MPO style), keeping the policy inside [-1, 1].
* M-step: maximise ``sum_j q_j log pi(a_j|s)`` for the policy split into a fixed-std part
  ``N(mu, sigma_target)`` and a fixed-mean part ``N(mu_target, sigma)``, subject to
  ``KL(pi_target || .) < epsilon_mean`` (resp. ``epsilon_std``) per action dimension, via
  Lagrange multipliers ``alpha`` trained by gradient descent on ``alpha (epsilon - KL)``.

All dual variables are stored before a softplus and clamped from below at ``min_log_dual``.

One gradient step (``MPOUpdater.step``) updates the critic, the actor and the duals
together with one Adam (three parameter groups, three learning rates). This equals TonicRL's
sequence "critic step, then actor step": the critic's gradient uses the target actor only
and the actor's gradient uses the target critic only, so neither depends on the other's
update within a step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional as F

from myomorph.rl.config import MPOConfig
from myomorph.rl.networks import Actor, ActorCritic, Critic

FLOAT_EPSILON = 1e-8
_HALF_LOG_2PI = 0.5 * math.log(2 * math.pi)


def gaussian_log_prob(x: torch.Tensor, loc: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
    """Element-wise log density of a diagonal normal (not summed over dimensions)."""
    z = (x - loc) / scale
    return -0.5 * z * z - torch.log(scale) - _HALF_LOG_2PI


def gaussian_kl(loc_p: torch.Tensor, scale_p: torch.Tensor, loc_q: torch.Tensor, scale_q: torch.Tensor) -> torch.Tensor:
    """Element-wise KL(N(loc_p, scale_p) || N(loc_q, scale_q))."""
    ratio = scale_p / scale_q
    diff = (loc_p - loc_q) / scale_q
    return 0.5 * (ratio * ratio + diff * diff - 1.0) - torch.log(ratio)


def make_adam(groups: list[dict]) -> torch.optim.Adam:
    """Adam with PyTorch's defaults over parameter groups, fused where the device allows."""
    fused = all(p.device.type in ("cpu", "cuda") for g in groups for p in g["params"])
    return torch.optim.Adam(groups, fused=fused)


def e_step(
    values: torch.Tensor, temperature: torch.Tensor, epsilon: float
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """E-step weights, the temperature's dual loss and its derivative.

    The dual is ``g(eta) = eta * (epsilon + mean_s log mean_j exp(Q_sj / eta))`` and its
    derivative ``epsilon + mean_s [logsumexp_j(Q_sj / eta) - log N - sum_j q_sj Q_sj / eta]``
    equals ``epsilon - mean_s KL(q_s || uniform)``.

    Args:
        values: ``(N, B)`` values of N sampled actions in B states.
        temperature: positive scalar tensor eta.
        epsilon: KL bound.

    Returns:
        ``(weights, loss, dloss_dtemperature)``; weights ``(N, B)`` sum to 1 over N.
    """
    tempered = values / temperature
    weights = torch.softmax(tempered, dim=0)
    log_mean_exp = torch.logsumexp(tempered, dim=0).mean() - math.log(values.shape[0])
    loss = temperature * (epsilon + log_mean_exp)
    grad = epsilon + log_mean_exp - (weights * tempered).sum(0).mean()
    return weights, loss, grad


@dataclass
class ActorGradients:
    """Output of ``MPOActorUpdater.gradients``.

    Attributes:
        outputs: the actor's ``(loc, scale)`` for the batch (attached to its graph, unless
            ``param_grads`` are given).
        output_grads: d loss / d ``(loc, scale)``, to back-propagate through the actor.
        dual_grad: d loss / d ``log_duals``.
        info: detached diagnostics.
        param_grads: the actor's parameter gradients, already back-propagated without
            autograd (``gradients(..., manual=True)``), or None.
    """

    outputs: tuple[torch.Tensor, torch.Tensor]
    output_grads: tuple[torch.Tensor, torch.Tensor]
    dual_grad: torch.Tensor
    info: dict[str, torch.Tensor]
    param_grads: list[torch.Tensor] | None = None


class MPOActorUpdater:
    """The MPO policy-improvement gradients, and the dual variables.

    The dual variables live in one parameter vector ``log_duals`` = [temperature, penalty
    temperature (if action penalisation), alpha_mean (k), alpha_std (k)], k = act_dim with
    per-dimension constraints, else 1. The gradients of the MPO loss with respect to the
    actor's outputs (mean and std) and to the duals are computed in closed form; they equal
    autograd's gradients of the loss written out (tested) with far fewer autograd nodes.

    Args:
        actor: the online actor.
        act_dim: action size (number of per-dimension multipliers).
        config: MPO settings.
    """

    def __init__(self, actor: Actor, act_dim: int, config: MPOConfig) -> None:
        self.actor = actor
        self.config = config
        device = next(actor.parameters()).device
        k = act_dim if config.per_dim_constraining else 1
        temps = [config.initial_log_temperature] * (2 if config.action_penalization else 1)
        init = temps + [config.initial_log_alpha_mean] * k + [config.initial_log_alpha_std] * k
        self.log_duals = nn.Parameter(torch.tensor(init, dtype=torch.float32, device=device))
        t = len(temps)
        self._mean = slice(t, t + k)
        self._std = slice(t + k, t + 2 * k)

    @property
    def log_temperature(self) -> torch.Tensor:
        """Pre-softplus E-step temperature (a view, shape (1,))."""
        return self.log_duals.detach()[0:1]

    @property
    def log_penalty_temperature(self) -> torch.Tensor:
        """Pre-softplus action-penalty temperature (a view, shape (1,))."""
        if not self.config.action_penalization:
            raise AttributeError("action_penalization is off")
        return self.log_duals.detach()[1:2]

    @property
    def log_alpha_mean(self) -> torch.Tensor:
        """Pre-softplus mean multipliers (a view, shape (k,))."""
        return self.log_duals.detach()[self._mean]

    @property
    def log_alpha_std(self) -> torch.Tensor:
        """Pre-softplus std multipliers (a view, shape (k,))."""
        return self.log_duals.detach()[self._std]

    def gradients(
        self,
        obs: torch.Tensor,
        actions: torch.Tensor,
        values: torch.Tensor,
        target_loc: torch.Tensor,
        target_scale: torch.Tensor,
        manual: bool = False,
    ) -> ActorGradients:
        """Clamps the duals, then computes the gradients of one MPO step.

        Args:
            obs: normalised observations ``(B, obs_dim)``.
            actions: actions sampled from the target policy ``(N, B, act_dim)``.
            values: their target-critic values ``(N, B)``.
            target_loc: target policy mean ``(B, act_dim)``.
            target_scale: target policy std ``(B, act_dim)``.
            manual: back-propagate through the actor here, without autograd
                (``Actor.output_gradients``, bit-identical), and return ``param_grads``;
                ignored unless ``actor.has_manual_gradients``.

        Returns:
            The actor outputs with their gradients, the dual gradient and diagnostics.
        """
        cfg = self.config
        manual = manual and self.actor.has_manual_gradients
        if manual:
            loc, scale, cache = self.actor.forward_cached(obs)
        else:
            loc, scale = self.actor(obs)
        with torch.no_grad():
            duals = self.log_duals
            duals.clamp_(min=cfg.min_log_dual)
            positive = F.softplus(duals) + FLOAT_EPSILON
            dual_grad = torch.sigmoid(duals)  # d softplus / d x, times dloss/d(positive) below
            weights, _, grad_t = e_step(values, positive[0], cfg.epsilon)
            dual_grad[0] *= grad_t
            if cfg.action_penalization:
                costs = -torch.linalg.vector_norm(actions - actions.clamp(-1, 1), dim=-1)
                penalty_weights, _, grad_p = e_step(costs, positive[1], cfg.epsilon_penalty)
                weights = weights + penalty_weights
                dual_grad[1] *= grad_p

            mu, sigma = loc.detach(), scale.detach()
            batch = mu.shape[0]
            w = weights.unsqueeze(-1)  # (N, B, 1)
            w_sum = w.sum(0)  # (B, 1)
            t_var = target_scale * target_scale
            # Weighted log-likelihood of the fixed-std N(mu, t_scale) and fixed-mean
            # N(t_loc, sigma) policies, and its gradients w.r.t. mu and sigma.
            log_p_mean = gaussian_log_prob(actions, mu, target_scale).sum(-1)
            log_p_std = gaussian_log_prob(actions, target_loc, sigma).sum(-1)
            policy_loss = -((weights * (log_p_mean + log_p_std)).sum(0).mean())
            grad_mu = ((w * actions).sum(0) - w_sum * mu) / (-batch * t_var)
            sq = (w * (actions - target_loc).square()).sum(0)
            grad_sigma = (w_sum / sigma - sq / sigma.pow(3)) / batch
            # Decoupled KL(pi_target || .) per dimension, and the multipliers' terms.
            d_mu = mu - target_loc
            kl_mean = 0.5 * d_mu.square() / t_var
            ratio = target_scale / sigma
            kl_std = 0.5 * (ratio.square() - 1.0) - torch.log(ratio)
            if cfg.per_dim_constraining:
                kl_mean, kl_std = kl_mean.mean(0), kl_std.mean(0)
            else:
                kl_mean, kl_std = kl_mean.sum(-1).mean(0, True), kl_std.sum(-1).mean(0, True)
            alpha_mean, alpha_std = positive[self._mean], positive[self._std]
            grad_mu += alpha_mean * d_mu / (batch * t_var)
            grad_sigma += alpha_std * (1.0 - ratio.square()) / (sigma * batch)
            dual_grad[self._mean] *= cfg.epsilon_mean - kl_mean
            dual_grad[self._std] *= cfg.epsilon_std - kl_std

        info = dict(
            policy_loss=policy_loss,
            kl_mean=kl_mean.mean(),
            kl_std=kl_std.mean(),
            temperature=positive[0],
            alpha_mean=alpha_mean.mean(),
            alpha_std=alpha_std.mean(),
            std=sigma.mean(),
        )
        if cfg.action_penalization:
            info["penalty_temperature"] = positive[1]
        param_grads = self.actor.output_gradients(cache, grad_mu, grad_sigma) if manual else None
        return ActorGradients((loc, scale), (grad_mu, grad_sigma), dual_grad, info, param_grads)


class ExpectedSarsaUpdater:
    """Regresses Q(s, a) on ``R + D * mean_j Q_target(s', a'_j)``, ``a'_j ~ pi_target(.|s')``.

    The target values are computed by the caller (the sampled target evaluation is shared
    with the actor update).

    Args:
        critic: the online critic.
    """

    def __init__(self, critic: Critic) -> None:
        self.critic = critic

    @staticmethod
    def targets(rewards: torch.Tensor, discounts: torch.Tensor, next_values: torch.Tensor) -> torch.Tensor:
        """Expected-SARSA targets from ``(N, B)`` target values of sampled next actions."""
        return rewards + discounts * next_values.mean(0)

    def loss(
        self, obs: torch.Tensor, actions: torch.Tensor, targets: torch.Tensor
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """MSE of ``Q(obs, actions)`` to ``targets``; returns the loss and diagnostics."""
        values = self.critic(obs, actions)
        loss = F.mse_loss(values, targets)
        return loss, dict(critic_loss=loss.detach(), q=values.detach().mean())

    @property
    def has_manual_gradients(self) -> bool:
        """Whether ``gradients`` applies to this critic (see ``Critic.mse_gradients``)."""
        return self.critic.has_manual_gradients

    def gradients(
        self, obs: torch.Tensor, actions: torch.Tensor, targets: torch.Tensor
    ) -> tuple[list[torch.Tensor], dict[str, torch.Tensor]]:
        """The gradients of ``loss`` (bit-identical to its ``backward()``) and its diagnostics,
        without autograd; for ``MPOUpdater.step(None, actor, critic_grads)``."""
        values, loss, grads = self.critic.mse_gradients(obs, actions, targets)
        return grads, dict(critic_loss=loss, q=values.mean())


class MPOUpdater:
    """Applies one combined gradient step to the critic, the actor and the duals.

    Args:
        model: online and target networks.
        actor_updater: provides the duals and the actor gradients.
        config: learning rates and gradient clips.
    """

    def __init__(self, model: ActorCritic, actor_updater: MPOActorUpdater, config: MPOConfig) -> None:
        self.config = config
        self.actor_params = list(model.actor.parameters())
        self.critic_params = list(model.critic.parameters())
        self.duals = actor_updater.log_duals
        self.optimizer = make_adam(
            [
                dict(params=self.actor_params, lr=config.lr_actor),
                dict(params=self.critic_params, lr=config.lr_critic),
                dict(params=[self.duals], lr=config.lr_dual),
            ]
        )
        self._params = self.actor_params + self.critic_params + [self.duals]
        self._fused_lists: list | None = None
        self._fused_state: dict | None = None

    def step(
        self,
        critic_loss: torch.Tensor | None,
        actor: ActorGradients,
        critic_grads: list[torch.Tensor] | None = None,
    ) -> None:
        """Back-propagates both objectives, clips, and takes one Adam step.

        Args:
            critic_loss: the critic's loss (with its graph), or None when ``critic_grads``
                are given instead.
            actor: the actor's outputs and their gradients, and the duals' gradient.
            critic_grads: the critic's parameter gradients (``ExpectedSarsaUpdater.gradients``).
        """
        cfg = self.config
        for p in self._params:
            p.grad = None  # what ``optimizer.zero_grad(set_to_none=True)`` does
        roots, root_grads = [], []
        if critic_grads is None:
            roots, root_grads = [critic_loss], [None]
        else:
            for p, grad in zip(self.critic_params, critic_grads, strict=True):
                p.grad = grad
        if actor.param_grads is None:
            roots += actor.outputs
            root_grads += actor.output_grads
        else:
            for p, grad in zip(self.actor_params, actor.param_grads, strict=True):
                p.grad = grad
        if roots:
            torch.autograd.backward(roots, root_grads)
        self.duals.grad = actor.dual_grad
        if cfg.clip_critic > 0:
            nn.utils.clip_grad_norm_(self.critic_params, cfg.clip_critic, foreach=True)
        if cfg.clip_actor > 0:  # TonicRL clips the duals with the actor's threshold too
            nn.utils.clip_grad_norm_(self.actor_params, cfg.clip_actor, foreach=True)
            nn.utils.clip_grad_norm_([self.duals], cfg.clip_actor)
        if not self._fused_step():
            self.optimizer.step()

    def _fused_step(self) -> bool:
        """``optimizer.step()`` without its per-call Python work, when that is exact.

        Calls the kernels ``torch.optim.Adam(fused=True).step`` calls (``_foreach_add_`` on
        the step counters, one ``_fused_adam_`` per parameter group) on the optimizer's own
        state tensors, so the numbers and ``optimizer.state_dict()`` are the same. Returns
        False (the caller then runs ``optimizer.step()``) until the state exists (the first
        step creates it), when a gradient is missing, or for settings this path does not
        cover (not fused, amsgrad, maximize, a weight decay).
        """
        opt = self.optimizer
        if self._fused_lists is None or self._fused_state is not opt.state:  # load_state_dict swaps it
            self._fused_lists = self._collect_fused_lists()
            self._fused_state = opt.state
        if not self._fused_lists or any(p.grad is None for p in self._params):
            return False
        torch._foreach_add_(self._fused_steps, 1)
        for group, (params, exp_avgs, exp_avg_sqs, steps) in zip(opt.param_groups, self._fused_lists):
            beta1, beta2 = group["betas"]
            torch._fused_adam_(
                params,
                [p.grad for p in params],
                exp_avgs,
                exp_avg_sqs,
                [],
                steps,
                amsgrad=False,
                lr=group["lr"],
                beta1=beta1,
                beta2=beta2,
                weight_decay=group["weight_decay"],
                eps=group["eps"],
                maximize=False,
                grad_scale=None,
                found_inf=None,
            )
        return True

    def _collect_fused_lists(self) -> list | None:
        lists = []
        for group in self.optimizer.param_groups:
            plain = group["fused"] and not (group["amsgrad"] or group["maximize"] or group["differentiable"])
            if not plain or group["weight_decay"] != 0 or isinstance(group["lr"], torch.Tensor):
                return None
            states = [self.optimizer.state.get(p) for p in group["params"]]
            if not all(s and {"step", "exp_avg", "exp_avg_sq"} <= s.keys() for s in states):
                return None
            lists.append(
                (
                    list(group["params"]),
                    [s["exp_avg"] for s in states],
                    [s["exp_avg_sq"] for s in states],
                    [s["step"] for s in states],
                )
            )
        self._fused_steps = [step for _, _, _, steps in lists for step in steps]
        return lists

    def state_dict(self) -> dict:
        """Dual variables and optimiser state."""
        return dict(log_duals=self.duals.detach().clone(), optimizer=self.optimizer.state_dict())

    def load_state_dict(self, state: dict) -> None:
        """Restores ``state_dict()`` output."""
        with torch.no_grad():
            self.duals.copy_(state["log_duals"])
        self.optimizer.load_state_dict(state["optimizer"])
        self._fused_lists = None
