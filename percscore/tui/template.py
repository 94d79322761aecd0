"""The score a new file starts from (``percscore preview NEW.pscore``).

It compiles as it is, shows each kind of token once so the highlighting teaches the
notation (docs/notation.md), and is two bars long so a first render takes seconds.
"""

from __future__ import annotations

TEMPLATE = '''\
# {title}: a new timpani exercise.
# A stroke: [mode][hand][duration][location]
#   [@drum][!dynamic], e.g. >R8c
# mode: ~ legato  - tenuto  > accent
#   ^ vertical accent  . staccato  * piston
# location: o one-third  c center  r rim
# (docs/notation.md has everything else)
title "{title}"
composer ""
meter 4/4
tempo 80
drum A 29in F2
seed 1

grip french
mode legato location one-third mf
R4 L R L | >R8 L R L -R4c .Lr |
'''


def new_score_text(title: str) -> str:
    """The template with ``title`` filled in (quotes removed, so it stays a string)."""
    clean = title.replace('"', "").strip() or "Untitled"
    return TEMPLATE.format(title=clean)
