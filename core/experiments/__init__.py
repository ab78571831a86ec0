"""The experiment registry. Adding a recipe: a module with ``EXPERIMENT``, listed here."""

from core.experiments import (anjidani2017, martin2019_basins, martin2019_biped_policy, martin2019_fig3_4,
                              martin2019_fit, martin2019_gait_events, martin2019_motion_library,
                              morimoto2003, morimoto2003_swing_leg, stilman2005_pendulum)
from core.experiments.base import Experiment, ExperimentResult

EXPERIMENTS: dict[str, Experiment] = {
    e.name: e for e in (stilman2005_pendulum.EXPERIMENT, martin2019_fig3_4.EXPERIMENT,
                        martin2019_basins.EXPERIMENT, martin2019_biped_policy.EXPERIMENT,
                        martin2019_fit.EXPERIMENT, martin2019_motion_library.EXPERIMENT,
                        martin2019_gait_events.EXPERIMENT, morimoto2003.EXPERIMENT,
                        morimoto2003_swing_leg.EXPERIMENT, anjidani2017.EXPERIMENT)}


def get_experiment(name: str) -> Experiment:
    try:
        return EXPERIMENTS[name]
    except KeyError:
        raise ValueError(f"unknown experiment '{name}'; known: {sorted(EXPERIMENTS)}") from None


__all__ = ["EXPERIMENTS", "Experiment", "ExperimentResult", "get_experiment"]
