"""PNG figures a researcher would rather look at than read: reward curves and populations."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import torch  # noqa: E402


def plot_reward_curve(rewards, envs_per_rollout: int, path: str | Path, title: str = "") -> None:
    """Mean reward per step of each rollout, against simulations done."""
    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=120)
    x = [(i + 1) * envs_per_rollout for i in range(len(rewards))]
    ax.plot(x, rewards, lw=1.2)
    ax.set_xlabel("simulations")
    ax.set_ylabel("mean reward per step")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_eval_curve(points: list[dict], standing_still: float, path: str | Path, title: str = "") -> None:
    """The deterministic policy's grid distance (and falls) against simulations, from the
    evaluations made during training; the standing-still distance for reference."""
    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=120)
    if points:
        x = [p["simulations"] for p in points]
        ax.plot(x, [p["grid_distance"] for p in points], "o-", lw=1.2, ms=3, label="grid mean distance")
        falls = ax.twinx()
        falls.plot(x, [p["grid_falls"] for p in points], "s--", lw=0.8, ms=2, color="tab:red", alpha=0.6)
        falls.set_ylabel("grid episodes fallen (of 125)", color="tab:red")
    ax.axhline(standing_still, color="grey", lw=0.8, ls=":", label="standing still")
    ax.set_xlabel("simulations")
    ax.set_ylabel("grid mean distance")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _command_space_axes():
    """A figure with one 3-D axes over the command space (vx, vy, yaw rate)."""
    fig = plt.figure(figsize=(5, 4.5), dpi=120)
    ax = fig.add_subplot(projection="3d")
    ax.set(xlabel="vx (m/s)", ylabel="vy (m/s)", zlabel="yaw rate (rad/s)", xlim=(-1, 1), ylim=(-1, 1), zlim=(-1, 1))
    return fig, ax


def _save(fig, ax, path: str | Path, title: str) -> None:
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_population(commands: torch.Tensor, ranks: torch.Tensor | None, path: str | Path, title: str = "") -> None:
    """The population in command space (vx, vy, yaw rate), coloured by Pareto rank (or by
    :func:`~mol_torchrl.curriculum.pareto.front_order`: rank plus crowding within the front)."""
    fig, ax = _command_space_axes()
    c = commands.detach().cpu()
    colour = ranks.detach().cpu().float() if ranks is not None else None
    points = ax.scatter(c[:, 0], c[:, 1], c[:, 2], c=colour, cmap="viridis_r", s=18, depthshade=False)
    if colour is not None:
        whole = bool((colour == colour.round()).all())
        label = "Pareto rank" if whole else "Pareto rank (+ crowding: darker = more crowded)"
        fig.colorbar(points, ax=ax, shrink=0.6, label=label)
    _save(fig, ax, path, title)


def plot_immigrants(commands: torch.Tensor, immigrant: torch.Tensor, path: str | Path, title: str = "") -> None:
    """A generation's told commands in command space: bred from parents (blue) or drawn uniformly
    by an immigrants variant (orange)."""
    fig, ax = _command_space_axes()
    c, mask = commands.detach().cpu(), immigrant.detach().cpu().bool()
    for rows, colour, label in ((~mask, "tab:blue", "bred"), (mask, "tab:orange", "immigrant (uniform)")):
        ax.scatter(c[rows, 0], c[rows, 1], c[rows, 2], c=colour, s=18, depthshade=False,
                   label=f"{label}: {int(rows.sum())}")
    ax.legend(loc="upper left")
    _save(fig, ax, path, title)


VARIANT_LABELS = {"magnitude": "achieved speed factor |normalize(v)| / sqrt(d)",
                  "progress": "learning progress |r(c) - r(nearest earlier c)|",
                  "learnability": "learnability 4 q (1 - q), q = 1 - |v - c| / |c|"}


def plot_variant(commands: torch.Tensor, values: torch.Tensor, name: str, path: str | Path, title: str = "") -> None:
    """The last generation's told commands in command space, coloured by what a MOL variant's
    fitness saw there (``magnitude``: the speed factor; ``progress``: learning progress; ``learnability``:
    ``4 q (1 - q)``)."""
    fig, ax = _command_space_axes()
    c, v = commands.detach().cpu(), values.detach().cpu().float()
    points = ax.scatter(c[:, 0], c[:, 1], c[:, 2], c=v, cmap="viridis", s=18, depthshade=False)
    fig.colorbar(points, ax=ax, shrink=0.6, label=VARIANT_LABELS.get(name, name))
    _save(fig, ax, path, title)


def plot_curves(curves: dict[str, list[float]], path: str | Path, title: str = "", xlabel: str = "rollout") -> None:
    """Several reward curves on one axis, one per named run."""
    fig, ax = plt.subplots(figsize=(7, 4), dpi=120)
    for name, values in curves.items():
        ax.plot(range(1, len(values) + 1), values, lw=1.2, label=name)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("mean reward per step")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
