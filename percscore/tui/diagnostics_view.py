"""The diagnostics panel: one line per error or warning, ``LINE:COL severity: message``.

Selecting an entry (Enter or a click) posts :class:`DiagnosticsPanel.Jump`, and the app
moves the editor's cursor to that position.
"""

from __future__ import annotations

from typing import Callable

from rich.text import Text
from textual.message import Message
from textual.widgets import OptionList
from textual.widgets.option_list import Option

from percscore.errors import Diagnostic

SEVERITY_STYLE = {"error": "bold #ff6b6b", "warning": "bold #e5c07b"}


def diagnostic_label(d: Diagnostic) -> Text:
    """``12:5 error: message`` (position omitted when the diagnostic has none)."""
    where = f"{d.line}:{d.col or 1} " if d.line else ""
    text = Text(no_wrap=False)
    text.append(where, style="bold")
    text.append(f"{d.severity}: ", style=SEVERITY_STYLE.get(d.severity, "bold"))
    text.append(d.message)
    if d.hint:
        text.append(f" ({d.hint})", style="italic dim")
    return text


class DiagnosticsPanel(OptionList):
    """The current diagnostics of the score, errors first, each in source order."""

    class Jump(Message):
        """Move the editor's cursor to 1-based ``line``/``col`` of ``file``."""

        def __init__(self, file: str, line: int, col: int) -> None:
            super().__init__()
            self.file = file
            self.line = line
            self.col = col

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.diagnostics: list[Diagnostic] = []

    def show(self, diagnostics: list[Diagnostic], *, is_main: Callable[[str], bool] = lambda f: True) -> None:
        """Replace the list; diagnostics of other (included) files, for which ``is_main``
        is false, keep their file name in front."""
        order = {"error": 0, "warning": 1}
        self.diagnostics = sorted(diagnostics, key=lambda d: (order.get(d.severity, 2), d.line, d.col))
        self.clear_options()
        opts = []
        for k, d in enumerate(self.diagnostics):
            label = diagnostic_label(d)
            if not is_main(d.file):
                label = Text.assemble((f"{d.file}: ", "dim"), label)
            opts.append(Option(label, id=f"d{k}"))
        if not opts:
            opts.append(Option(Text("no problems", style="italic #98c379"), id="none", disabled=True))
        self.add_options(opts)

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        event.stop()
        if event.option_id and event.option_id.startswith("d"):
            d = self.diagnostics[int(event.option_id[1:])]
            if d.line:
                self.post_message(self.Jump(d.file, d.line, d.col or 1))
