"""The virtual percussionist: a MuJoCo upper body with two mallets at the timpani.

Entry point: :func:`simulate` (timeline + mallet-tip trajectory -> Performance);
:func:`run_simulation` also gives its :class:`SimStats` (the passes the timing correction ran).
See docs/physics.md for the model, the controllers and the measured accuracy.
"""

from percscore.physics.simulation import CONTROLS, SimSettings, SimStats, run_simulation, simulate

__all__ = ["CONTROLS", "SimSettings", "SimStats", "run_simulation", "simulate"]
