"""PPO as the paper sets it up, from TorchRL modules: actor, critic, ``ClipPPOLoss`` and the
advantage estimators (TorchRL's GAE, and the paper's n-step return).

The paper's networks are three fully connected layers, 88-128-128-12 for the actor (a mean; the
exploration noise is a fixed std of 0.5) and 88-64-64-1 for the critic (29 184 and 9 792 weights
without biases). Ours take our observation: the 45 proprioceptive features and the 3-D command,
normalised by running statistics shared by actor and critic. The std is learned, state
independent, from 0.5 by default (``std="learned"``), or the paper's fixed 0.5 (``std="fixed"``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModuleBase
from torch import nn
from torchrl.data import Bounded
from torchrl.envs.utils import ExplorationType, exploration_type
from torchrl.modules import MLP, IndependentNormal, ProbabilisticActor
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

POLICY_KEYS = ("observation", "command")
LOG_PROB_KEY = "action_log_prob"  # where ProbabilisticActor, and so ClipPPOLoss, keep an action's log-probability
_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))  # as torch.distributions.Normal.log_prob writes it


class RunningNorm(nn.Module):
    """Normalises the concatenated policy inputs with running mean and variance (buffers, so they
    are checkpointed with the policy). Updated explicitly from collected batches, never inside a
    forward pass, so evaluation and collection stay pure."""

    def __init__(self, size: int, clip: float = 10.0, eps: float = 1e-8):
        super().__init__()
        self.register_buffer("mean", torch.zeros(size))
        self.register_buffer("var", torch.ones(size))
        self.register_buffer("count", torch.tensor(0.0))
        self.clip, self.eps = clip, eps

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        # in place: TorchRL's loss modules hold these very buffer tensors (functional parameters),
        # so reassigning them would leave the loss normalising with stale statistics
        x = x.reshape(-1, x.shape[-1]).float()
        n, mean, var = x.shape[0], x.mean(0), x.var(0, unbiased=False)
        total = self.count + n
        delta = mean - self.mean
        self.var.copy_((self.var * self.count + var * n + delta.pow(2) * self.count * n / total) / total)
        self.mean.add_(delta * n / total)
        self.count.copy_(total)

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        x = torch.cat(inputs, dim=-1)
        return ((x - self.mean) / torch.sqrt(self.var + self.eps)).clamp(-self.clip, self.clip)


class FixedNormalScale(nn.Module):
    """The paper's exploration: a fixed std, the same for every action and state."""

    def __init__(self, std: float):
        super().__init__()
        self.std = std

    def forward(self, loc: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return loc, torch.full_like(loc, self.std)


class NormalizedMLP(nn.Module):
    """RunningNorm (shared) -> MLP, with the policy inputs as separate arguments."""

    def __init__(self, norm: RunningNorm, mlp: nn.Module, head: nn.Module | None = None):
        super().__init__()
        self.norm, self.mlp, self.head = norm, mlp, head

    def forward(self, *inputs):
        out = self.mlp(self.norm(*inputs))
        return self.head(out) if self.head is not None else out


class KeyModule(TensorDictModuleBase):
    """An ``nn.Module`` on tensordict keys: its inputs from ``in_keys``, its outputs set under
    ``out_keys``. What ``TensorDictModule`` does, less its per-output conversion: tensordict 0.14's
    ``TensorDictModule`` passes every output through ``TensorDict.from_any``, which searches
    ``sys.path`` for pandas on each call when pandas is not imported, on every step and every
    minibatch (``benchmarks/training_throughput.py --isolate`` times it)."""

    def __init__(self, module: nn.Module, in_keys: Sequence[str], out_keys: Sequence[str]):
        super().__init__()
        self.module, self.in_keys, self.out_keys = module, list(in_keys), list(out_keys)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        out = self.module(*(tensordict.get(key) for key in self.in_keys))
        for key, value in zip(self.out_keys, out if isinstance(out, tuple) else (out,)):
            tensordict.set(key, value)
        return tensordict


class GaussianPolicy(TensorDictModuleBase):
    """The actor's collection path in one module: the Gaussian's ``loc`` and ``scale`` from the
    actor's network, an action drawn from it (its mean under a deterministic exploration type) and
    the action's log-probability, set straight into the tensordict.

    The same distribution as the :class:`ProbabilisticActor` the loss uses, drawn as it draws
    (``Normal.rsample``: ``loc + scale * eps``, ``eps`` from ``normal_()``), with the log-density
    written as ``Normal.log_prob`` writes it, summed over the action, from the same parameters: so
    the same actions and log-probabilities, bit for bit. ``ProbabilisticActor`` spends three
    module calls and a distribution object per step on it.

    What does not change from one step to the next is computed once per update of what it
    depends on (the :class:`StepConstants`): the normaliser's ``sqrt(var + eps)``, a
    state-independent scale and the log-density's ``2 scale^2`` and ``log scale``; each is the
    very tensor the step would compute, recomputed when a tensor it is made from holds other
    values (a norm update, an optimizer step, a loaded state dict). The network
    of a :func:`make_actor_critic` actor runs its layers' functions directly (``F.linear``,
    ``F.elu``: the modules' own calls, without ``nn.Module.__call__``); any other network is called.
    """

    def __init__(self, net: nn.Module, in_keys: Sequence[str] = POLICY_KEYS):
        super().__init__()
        self.net = net
        self.in_keys = list(in_keys)
        self.out_keys = ["loc", "scale", "action", LOG_PROB_KEY]
        self.constants = StepConstants()
        self._layers = _plain_layers(net)

    def _loc_and_scale(self, inputs) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """loc, scale, ``2 scale^2`` and ``log scale``."""
        net = self.net
        if self._layers is None:  # a network of another shape: its own forward, nothing cached
            loc, scale = net(*inputs)
            return loc, scale, 2 * scale**2, scale.log()
        norm = net.norm
        std = self.constants.get("std", (norm.var,), lambda: torch.sqrt(norm.var + norm.eps))
        h = ((torch.cat(inputs, dim=-1) - norm.mean) / std).clamp(-norm.clip, norm.clip)
        for function, layer in self._layers:
            h = function(h, layer)
        head, loc = net.head, h
        scale, two_var, log_scale = self.constants.get(
            ("scale", loc.shape, loc.dtype), tuple(head.parameters()), lambda: _scale_constants(head, loc))
        return loc, scale, two_var, log_scale

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        loc, scale, two_var, log_scale = self._loc_and_scale([tensordict.get(key) for key in self.in_keys])
        if exploration_type() == ExplorationType.RANDOM:  # collectors set it; otherwise the mean, as
            action = loc + torch.empty_like(loc).normal_() * scale  # ProbabilisticActor's default
        else:
            action = loc
        log_prob = (-((action - loc) ** 2) / two_var - log_scale - _LOG_SQRT_2PI).sum(-1)
        for key, value in zip(self.out_keys, (loc, scale, action, log_prob)):
            tensordict.set(key, value)
        return tensordict


class StepConstants:
    """Values computed from small tensors that change rarely (buffers, parameters), kept until
    one of those tensors holds other values. Checked by value, not by torch's in-place version
    counter: the fused Adam optimizer the recipe uses writes the parameters without counting it."""

    def __init__(self):
        self._entries: dict = {}

    def get(self, name, sources: tuple[torch.Tensor, ...], make):
        """The value ``make()`` gave when ``sources`` last held what they hold now, else anew."""
        entry = self._entries.get(name)
        if entry is None or not all(torch.equal(seen, now) for seen, now in zip(entry[0], sources)):
            with torch.no_grad():
                entry = self._entries[name] = (tuple(t.detach().clone() for t in sources), make())
        return entry[1]


def _scale_constants(head: nn.Module, loc: torch.Tensor):
    """A state-independent head's scale for ``loc``'s shape, ``2 scale^2`` and ``log scale``."""
    scale = head(loc)[1]
    return scale, 2 * scale**2, scale.log()


# module-level, not lambdas: a multi-process collector pickles the policy to spawn its workers
def _linear(h: torch.Tensor, layer: nn.Linear) -> torch.Tensor:
    return nn.functional.linear(h, layer.weight, layer.bias)


def _elu(h: torch.Tensor, layer: nn.ELU) -> torch.Tensor:
    return nn.functional.elu(h, layer.alpha)


def _plain_layers(net: nn.Module):
    """The layers of a :class:`NormalizedMLP` made of ``nn.Linear`` and ``nn.ELU`` with a
    state-independent head, as (function, arguments of the layer module) pairs, or None for any
    other network. The modules are kept, not their tensors: a collector's weight sync (TorchRL's
    multi-process collectors) or ``load_state_dict(assign=True)`` replaces a module's parameters,
    so each call reads them anew."""
    if not (isinstance(net, NormalizedMLP) and isinstance(net.norm, RunningNorm)
            and isinstance(net.head, (AddStateIndependentNormalScale, FixedNormalScale))
            and isinstance(net.mlp, nn.Sequential) and not getattr(net.mlp, "_reshape_out", False)):
        return None
    layers = []
    for layer in net.mlp:
        if type(layer) is nn.Linear:
            layers.append((_linear, layer))
        elif type(layer) is nn.ELU and not layer.inplace:
            layers.append((_elu, layer))
        else:
            return None
    return layers


def make_actor_critic(
    action_spec: Bounded,
    observation_dim: int,
    command_dim: int = 3,
    *,
    actor_cells: Sequence[int] = (128, 128),
    critic_cells: Sequence[int] = (64, 64),
    std: str = "learned",
    init_std: float = 0.5,
    device: torch.device | str = "cpu",
) -> tuple[ProbabilisticActor, KeyModule, RunningNorm]:
    """The actor (Gaussian around an MLP mean), the critic, and their shared input normaliser.
    ``collection_policy(actor)`` is the actor's one-module collection path."""
    check_exploration(std, init_std)
    in_features = observation_dim + command_dim
    action_dim = action_spec.shape[-1]
    norm = RunningNorm(in_features).to(device)
    scale = (
        AddStateIndependentNormalScale(action_dim, scale_mapping="exp", init_value=math.log(init_std), device=device)
        if std == "learned"
        else FixedNormalScale(init_std)
    )
    actor_mlp = MLP(in_features, action_dim, num_cells=list(actor_cells), activation_class=nn.ELU, device=device)
    actor_module = KeyModule(NormalizedMLP(norm, actor_mlp, scale), POLICY_KEYS, ["loc", "scale"])
    actor = ProbabilisticActor(
        actor_module,
        in_keys=["loc", "scale"],
        distribution_class=IndependentNormal,
        return_log_prob=True,
        spec=action_spec,
    )
    critic_mlp = MLP(in_features, 1, num_cells=list(critic_cells), activation_class=nn.ELU, device=device)
    critic = KeyModule(NormalizedMLP(norm, critic_mlp), POLICY_KEYS, ["state_value"])
    return actor, critic, norm


def collection_policy(actor: ProbabilisticActor) -> GaussianPolicy:
    """The one-module collection path of a :func:`make_actor_critic` actor, sharing its parameters."""
    return GaussianPolicy(actor.module[0].module, in_keys=actor.module[0].in_keys)


class NStepAdvantage(nn.Module):
    """The paper's n-step return as an advantage estimator (TorchRL has none built in).

    ``G_t = sum_{k<n} gamma^k r_{t+k} + gamma^n V(s_{t+n})``, cut at the end of an episode (no
    bootstrap after a termination; the value of the last next-state after a truncation or at
    the end of the batch). Writes ``"advantage"`` and ``"value_target"`` into a [B, T] batch,
    as TorchRL's GAE does.
    """

    def __init__(self, critic: KeyModule, gamma: float = 0.99, n: int = 4):
        super().__init__()
        check_advantage("nstep", n)
        self.critic, self.gamma, self.n = critic, gamma, n

    @torch.no_grad()
    def forward(self, batch: TensorDictBase) -> TensorDictBase:
        value = self.critic(batch.select(*POLICY_KEYS).clone())["state_value"]
        next_value = self.critic(batch["next"].select(*POLICY_KEYS).clone())["state_value"]
        reward = batch["next", "reward"]
        done, terminated = batch["next", "done"], batch["next", "terminated"]
        steps = batch.shape[-1]
        target = torch.zeros_like(value)
        alive = torch.ones_like(value, dtype=torch.bool)
        discount = 1.0
        t = torch.arange(steps, device=value.device)
        for k in range(self.n):
            idx = (t + k).clamp(max=steps - 1)
            r, d, term, v = reward[..., idx, :], done[..., idx, :], terminated[..., idx, :], next_value[..., idx, :]
            target = target + alive * discount * r
            ends = alive & (d | (t + k >= steps - 1).reshape(-1, 1) | (k == self.n - 1))
            target = target + ends * discount * self.gamma * v * (~term)
            alive = alive & ~ends
            discount *= self.gamma
        batch.set("value_target", target)
        batch.set("advantage", target - value)
        batch.set("state_value", value)
        return batch


def check_exploration(std: str, init_std: float) -> None:
    """Refuse an exploration std :func:`make_actor_critic` cannot build."""
    if std not in ("learned", "fixed"):
        raise ValueError(f"std={std!r}; expected 'learned' or 'fixed'.")
    if not (math.isfinite(init_std) and init_std > 0):
        raise ValueError(f"init_std={init_std}: expected a finite number > 0.")


def check_advantage(kind: str, n: int) -> None:
    """Refuse an advantage :func:`make_advantage` cannot build."""
    if kind not in ("gae", "nstep"):
        raise ValueError(f"advantage={kind!r}; expected 'gae' or 'nstep'.")
    if kind == "nstep" and not n >= 1:
        raise ValueError(f"n={n}: expected at least 1.")


def make_advantage(kind: str, critic: KeyModule, gamma: float = 0.99, lmbda: float = 0.95, n: int = 4):
    """``"gae"`` (TorchRL's GAE) or ``"nstep"`` (the paper's n-step return)."""
    check_advantage(kind, n)
    if kind == "gae":
        return GAE(gamma=gamma, lmbda=lmbda, value_network=critic, average_gae=False)
    return NStepAdvantage(critic, gamma=gamma, n=n)


def make_loss(actor: ProbabilisticActor, critic: KeyModule, *, clip: float = 0.2, entropy_coeff: float = 0.0,
              critic_coeff: float = 0.5, critic_loss: str = "smooth_l1") -> ClipPPOLoss:
    """TorchRL's clipped PPO loss with the paper's clip of 0.2; advantages come precomputed."""
    return ClipPPOLoss(
        actor,
        critic,
        clip_epsilon=clip,
        entropy_bonus=entropy_coeff > 0,
        entropy_coeff=entropy_coeff,
        critic_coeff=critic_coeff,
        loss_critic_type=critic_loss,
        normalize_advantage=True,
    )


class PPOUpdate:
    """U epochs of clipped PPO over one collected batch: advantages with the critic of each epoch,
    then every minibatch once: the loss's keys only (a minibatch's cost is mostly TorchRL's per-key
    plumbing), shuffled once an epoch in one gather. With ``compile``, a minibatch's losses are one
    ``torch.compile``d function, whose backward pass AOTAutograd compiles with it (TorchRL's own PPO
    recipes compile their update too), its guards skipped after the first call (benchmarks/README.md
    ``training_throughput_isolated`` times each).

    Args:
        loss_module: a :func:`make_loss` loss; its parameters are what ``optim`` steps.
        advantage: a :func:`make_advantage` estimator.
        optim: the optimizer.

    Keyword Args:
        epochs: U, passes over each batch.
        minibatches: per epoch.
        max_grad_norm: gradient clipping.
        compile: ``torch.compile`` the minibatch's losses (``compute_losses``).
        threads: torch threads while updating (the simulator's are idle then); 0 keeps torch's.

    Examples:
        >>> import torch
        >>> from torchrl.data import Bounded
        >>> from mol_torchrl.ppo import PPOUpdate, make_actor_critic, make_advantage, make_loss
        >>> actor, critic, norm = make_actor_critic(Bounded(-1.0, 1.0, shape=(4, 12)), 45)
        >>> loss = make_loss(actor, critic)
        >>> update = PPOUpdate(loss, make_advantage("gae", critic), torch.optim.Adam(loss.parameters()),
        ...                    epochs=1, minibatches=2)
        >>> sorted(update.loss_names)
        ['loss_critic', 'loss_objective']
    """

    def __init__(self, loss_module: ClipPPOLoss, advantage, optim: torch.optim.Optimizer, *, epochs: int = 2,
                 minibatches: int = 64, max_grad_norm: float = 1.0, compile: bool = False, threads: int = 0):
        self.loss_module, self.advantage, self.optim = loss_module, advantage, optim
        self.epochs, self.minibatches, self.max_grad_norm, self.threads = epochs, minibatches, max_grad_norm, threads
        # what the loss reads once advantages are in
        self.keys = [k for k in loss_module.in_keys if not (isinstance(k, tuple) and k[0] == "next")]
        self.keys += ["advantage", "value_target", "state_value"]
        self.loss_names = ["loss_objective", "loss_critic"] + (["loss_entropy"] if loss_module.entropy_bonus else [])
        # backward() is called outside the compiled function: inside, Dynamo stopped at it (a graph
        # break) and traced the whole function a second time (the two compiled-update tests: 77 s
        # against 58 s); the losses' graph brings its compiled backward either way
        self.compute_losses = torch.compile(self._losses) if compile else self._losses
        self._skip_guards, self._warm = compile, False  # guards skipped once warm (see _step)

    def _losses(self, minibatch: TensorDictBase) -> torch.Tensor:
        terms = self.loss_module(minibatch)
        return torch.stack([terms[name] for name in self.loss_names])

    def grad_step(self, minibatch: TensorDictBase) -> torch.Tensor:
        """One minibatch's (compiled) losses and their gradients; the losses."""
        losses = self.compute_losses(minibatch)
        losses.sum().backward()
        return losses.detach()

    def __call__(self, batch: TensorDictBase) -> dict[str, float]:
        """The epochs over ``batch``; the minibatches' mean losses."""
        losses, threads = [], torch.get_num_threads()
        if self.threads:
            torch.set_num_threads(self.threads)
        try:
            for _ in range(self.epochs):
                self._epoch(batch, losses)
        finally:
            torch.set_num_threads(threads)
        self._warm = True
        return dict(zip(self.loss_names, torch.stack(losses).mean(0).tolist()))

    def _step(self, minibatch: TensorDictBase) -> torch.Tensor:
        """The (compiled) forward and backward pass of one minibatch. After the first call every
        minibatch size of a run is compiled (its batch size is fixed, so are its chunks), and
        Dynamo's guards, which check on every call that the loss module and the minibatch still
        fit a compiled graph (a large share of a compiled minibatch: benchmarks/README.md
        ``training_throughput_isolated``), are skipped: the same graphs run, so the same numbers.
        What stays checked is the minibatch's shapes and dtypes; what the recipe never changes
        between updates (the modules' attributes, train mode, grad mode) is no longer looked at.
        A minibatch no compiled graph fits raises in torch; guards are then back on for good."""
        if not (self._skip_guards and self._warm):
            return self.grad_step(minibatch)
        try:
            with torch.compiler.set_stance("default", skip_guard_eval_unsafe=True):
                return self.grad_step(minibatch)
        except RuntimeError as error:  # raised before the graph runs: nothing was computed
            if "skip_guard_eval_unsafe" not in str(error):
                raise
            self._skip_guards = False
            return self.grad_step(minibatch)

    def _epoch(self, batch: TensorDictBase, losses: list) -> None:
        with torch.no_grad():
            self.advantage(batch)  # with the critic of this epoch
        flat = batch.select(*self.keys, strict=False).reshape(-1)
        order = torch.randperm(flat.shape[0])
        sizes = [len(idx) for idx in order.chunk(self.minibatches)]
        # one gather for the epoch, then views: the same minibatches as indexing each chunk
        for minibatch in flat[order].split(sizes):
            self.optim.zero_grad()
            losses.append(self._step(minibatch))
            torch.nn.utils.clip_grad_norm_(self.loss_module.parameters(), self.max_grad_norm)
            self.optim.step()
