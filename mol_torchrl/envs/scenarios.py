"""The paper's four operational scenarios, as named objects.

A scenario changes what the robot can do, never what it is asked to do:
- ``nominal``: every joint free;
- ``limited``: the hip abduction joints confined to +-1 degree (no lateral leg motion);
- ``back``: every hind-leg joint confined to +-1 degree (the hind legs become stilts);
- ``run``: policy outputs with |a| < 0.6 are set to 0 (only strong actions pass).

"Confined" means: the joint's range becomes +-``lock_degrees`` around its standing angle and
its position target is clipped to that range (see :func:`apply_scenario` in ``model.py``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass


@dataclass(frozen=True)
class Scenario:
    """An operational constraint on the quadruped.

    Attributes:
        name: the scenario's name.
        locked_joints: regular expressions; a joint whose name matches one is confined.
        lock_degrees: half-width of the confinement, around the standing angle.
        action_deadzone: actions with a magnitude below it are set to 0 (0 disables).
    """

    name: str
    locked_joints: tuple[str, ...] = ()
    lock_degrees: float = 1.0
    action_deadzone: float = 0.0

    def __post_init__(self):
        if not 0.0 <= self.action_deadzone < 1.0:
            raise ValueError(
                f"Scenario {self.name!r}: action_deadzone={self.action_deadzone} must lie in [0, 1)."
            )
        if self.lock_degrees <= 0:
            raise ValueError(f"Scenario {self.name!r}: lock_degrees={self.lock_degrees} must be > 0.")

    @property
    def lock_radians(self) -> float:
        return math.radians(self.lock_degrees)

    def locks(self, joint_name: str) -> bool:
        """Whether this scenario confines the joint called ``joint_name``."""
        return any(re.fullmatch(pattern, joint_name) for pattern in self.locked_joints)


SCENARIOS: dict[str, Scenario] = {
    "nominal": Scenario("nominal"),
    "limited": Scenario("limited", locked_joints=(r".*_hip_abduction",)),
    "back": Scenario("back", locked_joints=(r"H[LR]_.*",)),
    "run": Scenario("run", action_deadzone=0.6),
}


def get_scenario(scenario: str | Scenario) -> Scenario:
    """The scenario named ``scenario`` (or ``scenario`` itself when already a Scenario)."""
    if isinstance(scenario, Scenario):
        return scenario
    if scenario not in SCENARIOS:
        raise ValueError(f"Unknown scenario {scenario!r}; expected one of {sorted(SCENARIOS)}.")
    return SCENARIOS[scenario]
