"""percscore: notation-driven composition for timpani.

A ``.pscore`` text compiles to a timeline of strokes, becomes beat-centered gesture units
joined with C1 continuity, is played by a MuJoCo percussionist under hybrid IK + PD
control, and is heard through modal synthesis and seen through moderngl.  See
``percscore.pipeline`` for the one module that knows every stage.
"""

__version__ = "0.1.0"
