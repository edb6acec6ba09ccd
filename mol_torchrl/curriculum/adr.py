"""Automatic Domain Randomization over commands (OpenAI et al. 2019, arXiv 1910.07113): the paper's
ADR baseline.

Each dimension k has a range [low_k, high_k] that starts narrow around the space's center. A
command draws every dimension uniformly from its range, except that with probability ``p_b`` one
dimension (chosen uniformly) is pinned to its low or high bound (a coin flip): a *boundary
episode* for that bound. Its performance (the mean positive reward per step, in [0, 2]) goes to
the bound's buffer; when the buffer holds ``buffer_size`` results, their mean decides: >= t_high
widens the bound by ``delta`` (outwards, never past the command space), <= t_low narrows it
(inwards, never past the initial range); the buffer then empties. A result is one told command:
the recipe tells each command once per generation (its mean over the generation's last rollout), so a
bound decides every ``2 d m / (n p_b)`` generations, 58 at the paper's n = 50, d = 3, m = 240.

Like Random, ADR keeps an archive of every command told, from which NSGA-II survival picks the
population reported by ``population()``.

**``adr+episodes``** (not the paper's ADR: a baseline given the means to move at the budgets used
here). The paper's counting and m make a bound decide about once in a 20 000-simulation run, so
its box never passes 0.12 and it is a standing-still baseline. OpenAI et al. count episodes: here
a result is one told command's mean positive reward over *each* rollout of its generation
(``per_rollout``: R results per boundary command, the collector's ``rollout_positive``), with
m = 50 and delta = 0.05 (the thresholds stay the paper's ADR's, 0.6 and 1.2). The arithmetic, at
n = 50, p_b = 0.5, d = 3, R = 6: a bound gets n p_b / (2 d) = 4.17 boundary commands a generation,
so 25 results; it decides every m / 25 = 2 generations. From the initial half-width 0.1 to the
space's edge at 1.0 is 0.9 / delta = 18 widenings, 36 generations if every decision widens: 54%
of the quick preset's 66 told generations, leaving room for held or narrowed decisions, while a
decision still averages 50 results (12 commands, each over 6 rollouts). Two consequences of the
counting: when a buffer fills partway through a generation's results, the rest of them, measured
at the bound before it moved, start the emptied buffer (as results of OpenAI's asynchronous
workers do); and a run extended from its final checkpoint, which falls mid-generation, tells
that generation only the rollouts run since the resume (checkpoints within a run fall on
generation boundaries, so a crash-resume loses nothing).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDict

from mol_torchrl.curriculum.archive import CommandArchive
from mol_torchrl.curriculum.base import Bounds, Curriculum, td_or_none, to_state
from mol_torchrl.task.command_space import CommandSpace


class ADRCurriculum(Curriculum):
    """ADR with the paper's p_b = 0.5, delta = 0.02, m = 240; thresholds on the positive reward.

    Args:
        space, population_size, num_objectives, seed, device: see :class:`Curriculum`.
        p_b: probability that a command is a boundary sample.
        delta: step by which a bound moves.
        buffer_size: boundary results (m) per decision on a bound.
        t_low, t_high: performance thresholds (mean positive reward per step, in [0, 2]).
        initial_half_width: half-width of the initial ranges around the space's center, per
            dimension or one for all (in command units).
        performance_key: the told entry that measures performance.
        per_rollout: one result per boundary command per rollout of its generation (the told
            ``rollout_<performance_key>`` [n, R], which the curriculum collector provides when a
            curriculum's ``rollout_results`` is true) instead of one per generation.

    Examples:
        >>> from mol_torchrl.curriculum import ADRCurriculum
        >>> from mol_torchrl.task import CommandSpace
        >>> adr = ADRCurriculum(CommandSpace(), population_size=6, seed=0)
        >>> bool((adr.ask()["command"].abs() <= 0.1 + 1e-6).all())  # ranges start narrow around 0
        True
    """

    def __init__(
        self,
        space: CommandSpace | None = None,
        population_size: int = 50,
        *,
        num_objectives: int = 4,
        p_b: float = 0.5,
        delta: float = 0.02,
        buffer_size: int = 240,
        t_low: float = 0.6,
        t_high: float = 1.2,
        initial_half_width: float | Sequence[float] = 0.1,
        performance_key: str = "positive",
        per_rollout: bool = False,
        seed: int | None = None,
        device: torch.device | str = "cpu",
    ):
        super().__init__(space, population_size, num_objectives=num_objectives, seed=seed, device=device)
        if not 0.0 <= p_b <= 1.0:
            raise ValueError(f"p_b={p_b}: expected a probability in [0, 1].")
        if delta <= 0 or buffer_size < 1:
            raise ValueError(f"delta={delta} must be > 0 and buffer_size={buffer_size} >= 1.")
        if not t_low < t_high:
            raise ValueError(f"t_low={t_low} must be below t_high={t_high}.")
        half = torch.as_tensor(initial_half_width, dtype=torch.float32).expand(self.space.dim).clone()
        if (half < 0).any():
            raise ValueError(f"initial_half_width={initial_half_width}: expected >= 0.")
        self.p_b, self.delta, self.buffer_size, self.t_low, self.t_high = p_b, delta, buffer_size, t_low, t_high
        self.performance_key = performance_key
        self.per_rollout = self.rollout_results = per_rollout  # the collector then tells each rollout's results
        center = self.space.center
        self.initial_low = torch.maximum(center - half, self.space.low)
        self.initial_high = torch.minimum(center + half, self.space.high)
        self.low, self.high = self.initial_low.clone(), self.initial_high.clone()
        # one buffer per (dimension, side): side 0 is the low bound, 1 the high bound
        self.buffers = torch.zeros(self.space.dim, 2, buffer_size)
        self.counts = torch.zeros(self.space.dim, 2, dtype=torch.int64)
        # each bound's last decision: its buffer's mean performance (NaN before the first one)
        self.decided_mean = torch.full((self.space.dim, 2), float("nan"))
        self.archive = CommandArchive(self.device, self.space.population_keys)

    def _ask(self) -> torch.Tensor:
        n, d = self.population_size, self.space.dim
        u = torch.rand(n, d, generator=self.generator)
        commands = self.low + u * (self.high - self.low)
        boundary = torch.rand(n, generator=self.generator) < self.p_b
        dim = torch.randint(d, (n,), generator=self.generator)
        side = torch.randint(2, (n,), generator=self.generator)
        rows = boundary.nonzero().flatten()
        pinned = torch.where(side[rows] == 0, self.low[dim[rows]], self.high[dim[rows]])
        commands[rows, dim[rows]] = pinned
        self._boundary = (torch.where(boundary, dim, -1), side)
        return commands

    def _annotate(self, asked: TensorDict) -> None:
        dim, side = self._boundary
        asked["boundary_dim"], asked["boundary_side"] = dim.to(self.device), side.to(self.device)

    def _tell(self, told: TensorDict) -> None:
        self.archive.add(told)
        if self.performance_key not in told.keys():
            raise ValueError(f"ADR's tell() needs {self.performance_key!r} [n], the performance of each command.")
        key = f"rollout_{self.performance_key}" if self.per_rollout else self.performance_key
        if key not in told.keys():
            raise ValueError(f"ADR (per_rollout={self.per_rollout}) needs {key!r}, each command's performance"
                             f"{' in each rollout [n, R]' if self.per_rollout else ' [n]'}.")
        n = told.shape[0]
        performance = told[key].reshape(n, -1).float().cpu()  # [n, results per command]
        dims, sides = told["boundary_dim"].cpu(), told["boundary_side"].cpu()
        for i in (dims >= 0).nonzero().flatten().tolist():
            k, s = int(dims[i]), int(sides[i])
            for result in performance[i].tolist():  # in rollout order
                self.buffers[k, s, self.counts[k, s]] = result
                self.counts[k, s] += 1
                if self.counts[k, s] == self.buffer_size:
                    self._update_bound(k, s, float(self.buffers[k, s].mean()))
                    self.counts[k, s] = 0

    def _update_bound(self, k: int, side: int, mean: float) -> None:
        self.decided_mean[k, side] = mean
        step = self.delta if mean >= self.t_high else -self.delta if mean <= self.t_low else 0.0
        if side == 1:
            self.high[k] = min(max(float(self.high[k]) + step, float(self.initial_high[k])), float(self.space.high[k]))
        else:
            self.low[k] = max(min(float(self.low[k]) - step, float(self.initial_low[k])), float(self.space.low[k]))

    def diagnostics(self) -> dict[str, float]:
        """Each bound (``adr_low_vx``, ``adr_high_vx``, ...) and, once it has decided, the mean
        performance of its last full buffer (``adr_decided_low_vx``, ...): why a bound does or does
        not move, against ``t_low`` and ``t_high``."""
        out = {}
        for k, name in enumerate(self.space.names):
            for side, label in enumerate(("low", "high")):
                out[f"adr_{label}_{name}"] = float((self.low, self.high)[side][k])
                if not self.decided_mean[k, side].isnan():  # absent, not NaN: metrics.json stays JSON
                    out[f"adr_decided_{label}_{name}"] = float(self.decided_mean[k, side])
        return out

    def artifacts(self) -> dict[str, tuple]:
        """The base class's, and the sampling bounds (``"bounds"``)."""
        return {**super().artifacts(), "bounds": Bounds(self.low.clone(), self.high.clone())}

    def population(self) -> TensorDict:
        return self.archive.select(self.population_size) if len(self.archive) else self.ask()

    def _state(self) -> dict:
        return {
            "low": self.low.clone(), "high": self.high.clone(), "buffers": self.buffers.clone(),
            "counts": self.counts.clone(), "decided_mean": self.decided_mean.clone(),
            "archive": to_state(self.archive.data),
            "boundary": getattr(self, "_boundary", None),
        }

    def _load_state(self, state: dict) -> None:
        self.low, self.high = state["low"].clone(), state["high"].clone()
        self.buffers, self.counts = state["buffers"].clone(), state["counts"].clone()
        if "decided_mean" in state:  # absent from checkpoints written before decided means were kept
            self.decided_mean = state["decided_mean"].clone()
        self.archive.data = td_or_none(state["archive"], self.device)
        if state["boundary"] is not None:
            self._boundary = state["boundary"]
