"""Actor and critic networks of MPO, and their target copies.

Both networks take *normalised* observations: the agent normalises once per batch and
feeds the same tensor to the online and target networks (TonicRL shares one normaliser
between them too).
"""

from __future__ import annotations

import copy
from typing import Callable

import torch
from torch import nn
from torch.nn import functional as F

from myomorph.rl.config import MPOConfig
from myomorph.rl.normalizers import ReturnNormalizer

#: oneDNN's fused linear + ReLU (bias and activation in the product's epilogue). For bfloat16 it
#: gives ``addmm(...).relu_()``'s bits (tested) in a third less time: CPU ReLU on bfloat16
#: is a slow separate pass. None where the build has no oneDNN.
_LINEAR_RELU = getattr(torch.ops.mkldnn, "_linear_pointwise", None) if torch.backends.mkldnn.is_available() else None


def _activation(name: str) -> Callable[[torch.Tensor], torch.Tensor]:
    if name == "relu":
        return lambda x: F.relu(x, inplace=True)
    if name == "tanh":
        return torch.tanh
    if name == "elu":
        return F.elu
    raise ValueError(f"unknown activation {name!r}")


class Actor(nn.Module):
    """Gaussian policy: MLP torso, tanh mean head, softplus std head clamped to a range.

    Args:
        obs_dim: observation size.
        act_dim: action size.
        sizes: hidden widths.
        activation: hidden activation name.
        std_min: lower clamp of the std.
        std_max: upper clamp of the std.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        sizes: tuple[int, ...] = (256, 256),
        activation: str = "relu",
        std_min: float = 1e-4,
        std_max: float = 1.0,
    ) -> None:
        super().__init__()
        widths = (obs_dim,) + tuple(sizes)
        self.torso = nn.ModuleList(nn.Linear(a, b) for a, b in zip(widths[:-1], widths[1:]))
        self.loc = nn.Linear(widths[-1], act_dim)
        self.scale = nn.Linear(widths[-1], act_dim)
        self.std_min, self.std_max = std_min, std_max
        self._act = _activation(activation)
        self._act_name = activation

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Returns the mean and std of the action distribution for normalised ``obs``."""
        h = obs
        for layer in self.torso:  # F.linear on the layers' tensors: no module-call overhead
            h = self._act(F.linear(h, layer.weight, layer.bias))
        loc = torch.tanh(F.linear(h, self.loc.weight, self.loc.bias))
        scale = F.softplus(F.linear(h, self.scale.weight, self.scale.bias)).clamp(self.std_min, self.std_max)
        return loc, scale

    @property
    def has_manual_gradients(self) -> bool:
        """Whether ``forward_cached`` / ``output_gradients`` apply (ReLU torso)."""
        return self._act_name == "relu"

    @torch.no_grad()
    def forward_cached(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, tuple]:
        """``forward`` without autograd, also returning what ``output_gradients`` needs."""
        hidden = [obs]
        for layer in self.torso:
            hidden.append(F.relu(F.linear(hidden[-1], layer.weight, layer.bias), inplace=True))
        h = hidden[-1]
        loc = torch.tanh(F.linear(h, self.loc.weight, self.loc.bias))
        pre_scale = F.linear(h, self.scale.weight, self.scale.bias)
        softplus = F.softplus(pre_scale)
        return loc, softplus.clamp(self.std_min, self.std_max), (hidden, loc, pre_scale, softplus)

    @torch.no_grad()
    def output_gradients(self, cache: tuple, grad_loc: torch.Tensor, grad_scale: torch.Tensor) -> list[torch.Tensor]:
        """Parameter gradients for given gradients of ``(loc, scale)``, without autograd.

        Calls the kernels autograd calls for ``forward``'s operations (``tanh_backward``,
        the clamp's mask, ``softplus_backward``, ``mm`` and ``sum`` per linear layer,
        ``threshold_backward`` per ReLU; the torso's output gradient is the sum of the two
        heads'), so the values equal ``torch.autograd.backward((loc, scale), (grad_loc,
        grad_scale))``'s bit for bit (tested). ``cache`` is ``forward_cached``'s.

        Returns:
            The gradients in the order of ``self.parameters()``.
        """
        hidden, loc, pre_scale, softplus = cache
        h = hidden[-1]
        inside = (softplus >= self.std_min).logical_and_(softplus <= self.std_max)
        grad_softplus = torch.where(inside, grad_scale, torch.zeros((), dtype=grad_scale.dtype))
        grad_pre_scale = torch.ops.aten.softplus_backward(grad_softplus, pre_scale, 1.0, 20.0)
        grad_pre_loc = torch.ops.aten.tanh_backward(grad_loc, loc)
        heads = [grad_pre_loc.t().mm(h), grad_pre_loc.sum(0), grad_pre_scale.t().mm(h), grad_pre_scale.sum(0)]
        grad = grad_pre_loc.mm(self.loc.weight) + grad_pre_scale.mm(self.scale.weight)
        torso: list[torch.Tensor] = []
        for i in range(len(self.torso) - 1, -1, -1):
            grad = torch.ops.aten.threshold_backward(grad, hidden[i + 1], 0)
            torso[:0] = [grad.t().mm(hidden[i]), grad.sum(0)]
            if i > 0:
                grad = grad.mm(self.torso[i].weight)
        return torso + heads


class Critic(nn.Module):
    """State-action value MLP on the concatenation of observation and action.

    The first layer is stored split into an observation block and an action block, which is
    the same function as one linear layer on ``[obs, action]`` (and is initialised as one),
    but lets ``forward`` evaluate many sampled actions per state without repeating the
    observation block.

    Args:
        obs_dim: observation size.
        act_dim: action size.
        sizes: hidden widths.
        activation: hidden activation name.
        return_normalizer: optional squashing of the output into the return range.
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        sizes: tuple[int, ...] = (256, 256),
        activation: str = "relu",
        return_normalizer: ReturnNormalizer | None = None,
    ) -> None:
        super().__init__()
        first = nn.Linear(obs_dim + act_dim, sizes[0])  # default init as one layer
        self.w_obs = nn.Parameter(first.weight.detach()[:, :obs_dim].clone())
        self.w_act = nn.Parameter(first.weight.detach()[:, obs_dim:].clone())
        self.b_in = nn.Parameter(first.bias.detach().clone())
        widths = tuple(sizes)
        self.torso = nn.ModuleList(nn.Linear(a, b) for a, b in zip(widths[:-1], widths[1:]))
        self.value = nn.Linear(widths[-1], 1)
        self.return_normalizer = return_normalizer
        self._act = _activation(activation)
        self._relu = activation == "relu"
        self._buffers_many: dict[tuple, list[torch.Tensor]] = {}

    CHUNK_ROWS = 1024
    """Rows per block of the many-sample forward (``_forward_many``): 1024 rows of 256
    floats are 1 MB, so a block's two hidden layers fit a 2 MB L2 cache together (512 and
    2048 measured no faster; unblocked is 3-5 % slower at batch 256)."""

    def forward(
        self, obs: torch.Tensor, actions: torch.Tensor, hidden_dtype: torch.dtype | None = None
    ) -> torch.Tensor:
        """Returns Q values.

        Args:
            obs: normalised observations, shape ``(B, obs_dim)``.
            actions: shape ``(B, act_dim)``, or ``(N, B, act_dim)`` for N actions per state.
            hidden_dtype: compute the hidden layers in this dtype (``torch.bfloat16``: see
                ``MPOConfig.target_precision``); only for ``(N, B, act_dim)`` actions without
                autograd and a ReLU torso. None: the actions' dtype.

        Returns:
            Q values of shape ``(B,)`` or ``(N, B)``, in the actions' dtype.
        """
        if actions.dim() == 3 and self._relu and not torch.is_grad_enabled():
            return self._forward_many(obs, actions, hidden_dtype)
        if hidden_dtype is not None:
            raise ValueError("Critic: hidden_dtype needs (N, B, act_dim) actions, no autograd and a ReLU torso")
        return self._forward_generic(obs, actions)

    @property
    def has_manual_gradients(self) -> bool:
        """Whether ``mse_gradients`` applies (ReLU torso, no return normaliser)."""
        return self._relu and self.return_normalizer is None

    @torch.no_grad()
    def mse_gradients(
        self, obs: torch.Tensor, actions: torch.Tensor, targets: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, list[torch.Tensor]]:
        """``F.mse_loss(self(obs, actions), targets)`` and its parameter gradients, without autograd.

        The forward is ``_forward_generic``'s operations; the backward calls the kernels
        autograd calls for them (``mse_loss_backward``, ``mm`` and ``sum`` per linear layer,
        ``threshold_backward`` per ReLU), so the values equal ``loss.backward()``'s bit for
        bit (tested), without building and walking a graph. Needs ``has_manual_gradients``.

        Returns:
            ``(values (B,), loss, gradients in the order of self.parameters())``.
        """
        if not self.has_manual_gradients:
            raise ValueError("Critic.mse_gradients needs a ReLU torso and no return normaliser")
        h = F.linear(actions, self.w_act)
        h += F.linear(obs, self.w_obs, self.b_in)
        hidden = [F.relu(h, inplace=True)]
        for layer in self.torso:
            hidden.append(F.relu(F.linear(hidden[-1], layer.weight, layer.bias), inplace=True))
        values = F.linear(hidden[-1], self.value.weight, self.value.bias).squeeze(-1)
        loss = F.mse_loss(values, targets)
        grad = torch.ops.aten.mse_loss_backward(torch.ones_like(loss), values, targets, 1).unsqueeze(-1)
        grads = [grad.t().mm(hidden[-1]), grad.sum(0)]  # value head: weight, bias
        grad = grad.mm(self.value.weight)
        for layer, inputs, outputs in zip(reversed(self.torso), reversed(hidden[:-1]), reversed(hidden[1:])):
            grad = torch.ops.aten.threshold_backward(grad, outputs, 0)
            grads[:0] = [grad.t().mm(inputs), grad.sum(0)]
            grad = grad.mm(layer.weight)
        grad = torch.ops.aten.threshold_backward(grad, hidden[0], 0)
        grads[:0] = [grad.t().mm(obs), grad.t().mm(actions), grad.sum(0)]  # w_obs, w_act, b_in
        return values, loss, grads

    def _forward_generic(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        h = F.linear(actions, self.w_act)
        h += F.linear(obs, self.w_obs, self.b_in)  # broadcasts over a leading sample axis
        h = self._act(h)
        for layer in self.torso:
            h = self._act(layer(h))
        out = self.value(h).squeeze(-1)
        if self.return_normalizer is not None:
            out = self.return_normalizer(out)
        return out

    def _forward_many(
        self, obs: torch.Tensor, actions: torch.Tensor, hidden_dtype: torch.dtype | None = None
    ) -> torch.Tensor:
        """``forward`` for ``(N, B, act_dim)`` actions without autograd, bit-identical to it.

        The same operations on every row (``mm``, ``add_``, ``addmm``, ``relu_``, the value
        head's ``addmm``), written into hidden-layer buffers kept between calls: the
        ``N * B`` rows (8,000 in an MPO update with batch 100, 20,480 with batch 256) make
        hidden layers of 8-20 MB, which should not be freshly allocated (page faults) on
        every call. The hidden layers are computed in blocks of whole samples of about
        ``CHUNK_ROWS`` rows, so that a block stays in the core's L2 cache from one
        element-wise pass to the next; the last hidden layer is kept whole and the value
        head runs once over all rows. (The 256-wide products give the same numbers per row
        whatever the block, the 1-wide value head does not: MKL's matrix-vector kernel
        depends on the row count. Tested against ``_forward_generic``.)

        With a ``hidden_dtype`` other than the actions' (bfloat16), the observation block
        and the weights are rounded to it once per call, the products accumulate in fp32
        and round their outputs to it, and the value head runs per block in the actions'
        dtype (no bit-identity to keep there). The torso layers then run as oneDNN's fused
        linear + ReLU (:data:`_LINEAR_RELU`: the same bits as ``addmm`` then ``relu_``).
        """
        n, b, act_dim = actions.shape
        rows_all = n * b
        dtype = hidden_dtype or actions.dtype
        low = dtype != actions.dtype
        k = max(1, min(n, self.CHUNK_ROWS // max(b, 1)))  # samples per block
        key = (k * b, rows_all, dtype, actions.device, torch.is_inference_mode_enabled())
        bufs = self._buffers_many.get(key)
        if bufs is None:
            widths = [self.w_act.shape[0]] + [layer.out_features for layer in self.torso]
            rows = [k * b] * (len(widths) - 1) + [k * b if low else rows_all]  # the last whole for the head
            bufs = [torch.empty(r, w, dtype=dtype, device=actions.device) for r, w in zip(rows, widths)]
            self._buffers_many = {key: bufs}  # one geometry at a time
        flat = actions.reshape(rows_all, act_dim).to(dtype)
        obs_block = F.linear(obs, self.w_obs, self.b_in).to(dtype)
        w_act_t, last = self.w_act.t().to(dtype), bufs[-1]
        fused = low and _LINEAR_RELU is not None  # bfloat16 torso layers as one oneDNN call each
        torso = [
            (layer.bias.to(dtype), (layer.weight if fused else layer.weight.t()).to(dtype)) for layer in self.torso
        ]
        values = torch.empty(rows_all, dtype=actions.dtype, device=actions.device) if low else None
        for first in range(0, n, k):
            block = slice(first * b, min(first + k, n) * b)
            m = block.stop - block.start
            outs = [buf[:m] for buf in bufs[:-1]] + [last[:m] if low else last[block]]
            h = torch.mm(flat[block], w_act_t, out=outs[0])
            h.view(-1, b, h.shape[1]).add_(obs_block)  # broadcasts over the block's samples
            h.relu_()
            for (bias, weight), out in zip(torso, outs[1:]):
                if fused:
                    h = _LINEAR_RELU(h, weight, bias, "relu", [], "")
                else:
                    h = torch.addmm(bias, h, weight, out=out).relu_()
            if low:
                values[block] = F.linear(h.to(actions.dtype), self.value.weight, self.value.bias).squeeze(-1)
        if low:
            out = values.view(n, b)
        else:
            out = F.linear(last, self.value.weight, self.value.bias).view(n, b)
        if self.return_normalizer is not None:
            out = self.return_normalizer(out)
        return out


class ActorCritic(nn.Module):
    """The online actor and critic with frozen target copies.

    Args:
        obs_dim: observation size.
        act_dim: action size.
        config: network settings are read from it.
        return_normalizer: optional, shared by the online and target critic.
    """

    def __init__(
        self, obs_dim: int, act_dim: int, config: MPOConfig, return_normalizer: ReturnNormalizer | None = None
    ) -> None:
        super().__init__()
        self.actor = Actor(obs_dim, act_dim, config.actor_sizes, config.activation, config.std_min, config.std_max)
        self.critic = Critic(obs_dim, act_dim, config.critic_sizes, config.activation, return_normalizer)
        self.target_actor = copy.deepcopy(self.actor)
        self.target_critic = copy.deepcopy(self.critic)
        self.target_critic.return_normalizer = return_normalizer  # shared, not copied
        for net in (self.target_actor, self.target_critic):
            for p in net.parameters():
                p.requires_grad_(False)
        self._online = [p for net in (self.actor, self.critic) for p in net.parameters()]
        self._target = [p for net in (self.target_actor, self.target_critic) for p in net.parameters()]

    @torch.no_grad()
    def update_targets(self, tau: float) -> None:
        """Polyak averaging: ``target <- (1 - tau) * target + tau * online``."""
        torch._foreach_mul_(self._target, 1.0 - tau)
        torch._foreach_add_(self._target, self._online, alpha=tau)
