"""The console scripts of an installed mol_torchrl: the recipes (shipped as ``mol_torchrl.recipes``),
whose ``main`` returns what it measured; a console script's exit status is 0 on success."""


def train() -> None:
    """``mol-torchrl-train``: recipes/ppo_mol.py (same flags; ``--help``)."""
    from mol_torchrl.recipes.ppo_mol import main

    main()


def compare() -> None:
    """``mol-torchrl-compare``: recipes/compare.py."""
    from mol_torchrl.recipes.compare import main

    main()


def play() -> None:
    """``mol-torchrl-play``: recipes/play.py."""
    from mol_torchrl.recipes.play import main

    main()


def export() -> None:
    """``mol-torchrl-export``: recipes/export.py."""
    from mol_torchrl.recipes.export import main

    main()
