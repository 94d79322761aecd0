"""The terminal preview (``percscore preview FILE``): edit a score and see and hear it live.

Entry point: :class:`~percscore.tui.app.PreviewApp` (``PreviewApp(path).run()``).  The
widgets are in their own modules: ``editor`` (TextArea with notation highlighting from
``highlight``), ``diagnostics_view``, ``timeline_view``, ``gesture_view``; ``dialogs``
holds the modal screens and ``summary`` the evaluation numbers.
"""

from __future__ import annotations


def run_preview(path: str) -> int:
    """Run the preview app on ``path`` (created from a template when missing)."""
    from percscore.tui.app import PreviewApp

    PreviewApp(path).run()
    return 0
