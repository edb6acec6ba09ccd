"""The default Rerun layout: command space, objective space, training curves, gait traces; on a
terrain, the population's tiles in the (type, difficulty) plane too."""

from __future__ import annotations

from mol_torchrl.viz.lazy import rrb


def default_blueprint(terrain: bool = False) -> rrb.Blueprint:
    populations = [rrb.Spatial3DView(name="Command space (vx, vy, yaw rate)", origin="/command_space"),
                   rrb.Spatial3DView(name="Objective space", origin="/objective_space")]
    if terrain:
        populations.append(rrb.Spatial2DView(name="Terrain space (type, difficulty)", origin="/terrain_space"))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(*populations),
            rrb.Vertical(
                rrb.Spatial3DView(name="Robot", origin="/robot"),
                rrb.Tabs(
                    rrb.TimeSeriesView(name="Joint angles", origin="/gait/joints"),
                    rrb.TimeSeriesView(name="Commanded vs achieved", origin="/gait/velocity"),
                    rrb.TimeSeriesView(name="Foot contacts", origin="/gait/contacts"),
                ),
            ),
            rrb.Tabs(
                rrb.TimeSeriesView(name="Grid evaluation", origin="/training/eval"),
                rrb.TimeSeriesView(name="Reward", origin="/training/reward"),
                rrb.TimeSeriesView(name="Curriculum", origin="/training/curriculum"),
                rrb.TimeSeriesView(name="Metrics", origin="/training/metrics"),
                rrb.TimeSeriesView(name="Losses", origin="/training/loss"),
            ),
            column_shares=[2, 2, 1.5],
        ),
        # a replay opens on the curves' timeline, where the population and the gaits' last poses
        # are logged too (on ``step`` only the gait traces would show; ``generation`` has no curves)
        rrb.TimePanel(timeline="simulations", state="collapsed"),
        collapse_panels=True,
    )
