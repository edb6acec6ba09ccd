"""The space of velocity commands (vx, vy, yaw rate): bounds, validation, sampling, grid, octants.

A curriculum's decision vectors are points of a space; the space also says which population keys
hold them (:attr:`CommandSpace.population_keys`, :meth:`split`, :meth:`join`): here one, ``command``.
:class:`~mol_torchrl.task.TaskSpace` extends the box by a terrain tile and splits its vectors over
``command`` and ``terrain``.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch

NAMES = ("vx", "vy", "wz")


class CommandSpace:
    """A box of commands, ``low <= c <= high`` per dimension (default +-1 m/s, m/s, rad/s).

    Args:
        low, high: bounds per dimension (``low < high`` everywhere, finite).
        names: one name per dimension.

    Examples:
        >>> from mol_torchrl.task import CommandSpace
        >>> space = CommandSpace()
        >>> space.grid(5).shape, space.num_octants
        (torch.Size([125, 3]), 8)
        >>> space.validate(torch.tensor([[0.5, -1.0, 0.0]]))
        tensor([[ 0.5000, -1.0000,  0.0000]])
    """

    def __init__(
        self,
        low: Sequence[float] = (-1.0, -1.0, -1.0),
        high: Sequence[float] = (1.0, 1.0, 1.0),
        names: Sequence[str] = NAMES,
    ):
        self.low = torch.as_tensor(low, dtype=torch.float32).reshape(-1)
        self.high = torch.as_tensor(high, dtype=torch.float32).reshape(-1)
        if self.low.shape != self.high.shape or len(names) != self.low.numel():
            raise ValueError(
                f"low {tuple(low)}, high {tuple(high)} and names {tuple(names)} must have one entry per dimension."
            )
        if not (torch.isfinite(self.low).all() and torch.isfinite(self.high).all()):
            raise ValueError(f"Command bounds must be finite; got low={tuple(low)}, high={tuple(high)}.")
        bad = (self.low >= self.high).nonzero().flatten().tolist()
        if bad:
            k = bad[0]
            raise ValueError(
                f"Command bound of {names[k]!r}: low={float(self.low[k])} must be below high={float(self.high[k])}."
            )
        self.names = tuple(names)

    # the population keys a decision vector is split into (TaskSpace: ("command", "terrain"))
    population_keys: tuple[str, ...] = ("command",)

    @property
    def command(self) -> CommandSpace:
        """The velocity-command part of the space: this space itself (a TaskSpace's first dimensions)."""
        return self

    def split(self, vectors: torch.Tensor) -> dict[str, torch.Tensor]:
        """Decision vectors [n, dim] as the population's entries: ``{"command": vectors}``."""
        return {"command": vectors}

    def join(self, population) -> torch.Tensor:
        """The decision vectors [n, dim] of a population (a TensorDict): its ``command``."""
        return population.get("command")

    @property
    def dim(self) -> int:
        return self.low.numel()

    @property
    def center(self) -> torch.Tensor:
        return (self.low + self.high) / 2

    @property
    def half_range(self) -> torch.Tensor:
        return (self.high - self.low) / 2

    def _bounds(self, like: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.low.to(like.device, like.dtype), self.high.to(like.device, like.dtype)

    def same_box(self, other: CommandSpace) -> bool:
        """Whether ``other`` has these very bounds."""
        return torch.equal(self.low, other.low) and torch.equal(self.high, other.high)

    def validate(self, commands: torch.Tensor, tolerance: float = 1e-5) -> torch.Tensor:
        """Return ``commands`` if it is a finite [..., dim] tensor within the bounds; raise otherwise."""
        commands = torch.as_tensor(commands)
        if commands.ndim < 1 or commands.shape[-1] != self.dim:
            raise ValueError(f"commands have shape {tuple(commands.shape)}; expected (..., {self.dim}).")
        if not torch.isfinite(commands).all():
            raise ValueError(f"commands hold NaN or inf: {commands[~torch.isfinite(commands).all(-1)][:3].tolist()}.")
        low, high = self._bounds(commands.float())
        outside = ((commands < low - tolerance) | (commands > high + tolerance)).any(-1)
        if outside.any():
            raise ValueError(
                f"commands {commands[outside][:3].tolist()} lie outside the command space "
                f"[{self.low.tolist()}, {self.high.tolist()}]."
            )
        return commands

    def sample(self, n: int, generator: torch.Generator | None = None, device=None) -> torch.Tensor:
        """``n`` commands uniform in the box, [n, dim]."""
        if n <= 0:
            raise ValueError(f"n={n} commands: expected a positive number.")
        u = torch.rand(n, self.dim, generator=generator)
        return (self.low + u * (self.high - self.low)).to(device or "cpu")

    def clip(self, commands: torch.Tensor) -> torch.Tensor:
        low, high = self._bounds(commands)
        return torch.maximum(torch.minimum(commands, high), low)

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        """Map the box onto [-1, 1]^dim (works for any vector in command units, e.g. velocities)."""
        low, high = self._bounds(x)
        return 2 * (x - low) / (high - low) - 1

    def grid(self, points_per_dim: int = 5) -> torch.Tensor:
        """The regular grid of ``points_per_dim ** dim`` commands spanning the bounds (5^3 = 125)."""
        if points_per_dim < 2:
            raise ValueError(f"points_per_dim={points_per_dim}: expected at least 2.")
        axes = [torch.linspace(float(lo), float(hi), points_per_dim) for lo, hi in zip(self.low, self.high)]
        return torch.cartesian_prod(*axes).reshape(-1, self.dim)

    @property
    def num_octants(self) -> int:
        return 2**self.dim

    def octant(self, commands: torch.Tensor) -> torch.Tensor:
        """The octant index (0 .. 2^dim - 1) of each command: bit k set where dimension k lies at or
        above the box's center."""
        above = (commands >= self.center.to(commands.device, commands.dtype)).long()
        weights = 2 ** torch.arange(self.dim, device=commands.device)
        return (above * weights).sum(-1)

    def __repr__(self) -> str:
        return f"CommandSpace(low={self.low.tolist()}, high={self.high.tolist()}, names={self.names})"
