"""The recipes: scripts to read top to bottom and run (``python recipes/ppo_mol.py``). An installed
wheel ships them as ``mol_torchrl.recipes``, behind the ``mol-torchrl-*`` console scripts."""
