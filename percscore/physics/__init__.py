"""The virtual percussionist: a MuJoCo upper body with two mallets at the timpani.

Entry point: :func:`simulate` (timeline + mallet-tip trajectory -> Performance).
See docs/physics.md for the model, the controllers and the measured accuracy.
"""

from percscore.physics.simulation import CONTROLS, SimSettings, simulate

__all__ = ["CONTROLS", "SimSettings", "simulate"]
