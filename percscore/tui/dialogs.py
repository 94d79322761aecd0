"""Modal screens: the unsaved-changes prompt and the evaluation summary."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Label, Static


class QuitScreen(ModalScreen[str]):
    """Ask what to do with unsaved changes.  Dismisses with "save", "discard" or "cancel"."""

    BINDINGS = [
        Binding("escape", "choose('cancel')", "Cancel"),
        Binding("s", "choose('save')", "Save & quit", show=False),
        Binding("d", "choose('discard')", "Discard", show=False),
    ]

    def __init__(self, name: str) -> None:
        super().__init__()
        self._file = name

    def compose(self) -> ComposeResult:
        with Vertical(id="dialog"):
            yield Label(f"{self._file} has unsaved changes.", id="question")
            yield Label("Save them before quitting?")
            with Horizontal(id="buttons"):
                yield Button("Save & quit", variant="primary", id="save")
                yield Button("Discard", variant="error", id="discard")
                yield Button("Cancel", id="cancel")

    def on_mount(self) -> None:
        self.query_one("#save", Button).focus()

    def on_button_pressed(self, event: Button.Pressed) -> None:
        event.stop()
        self.dismiss(event.button.id or "cancel")

    def action_choose(self, choice: str) -> None:
        self.dismiss(choice)


class _TextScreen(ModalScreen[None]):
    """A wide modal with text and a Close button; subclasses say what text."""

    def body(self) -> ComposeResult:
        """The widgets above the Close button (none here; subclasses add theirs)."""
        yield from ()

    def compose(self) -> ComposeResult:
        with Vertical(id="dialog", classes="-wide"):
            yield from self.body()
            with Horizontal(id="buttons"):
                yield Button("Close", id="close")

    def on_button_pressed(self, event: Button.Pressed) -> None:
        event.stop()
        self.dismiss(None)

    def action_close(self) -> None:
        self.dismiss(None)


class SummaryScreen(_TextScreen):
    """The evaluation summary of the last simulation (impact timing, counts)."""

    BINDINGS = [Binding("escape,q,enter", "close", "Close")]

    def __init__(self, title: str, lines: list[str]) -> None:
        super().__init__()
        self._title = title
        self._lines = lines

    def body(self) -> ComposeResult:
        yield Label(self._title, id="question")
        yield Static("\n".join(self._lines), id="summary-text")


HELP_TEXT = """\
Keys
  Ctrl+S  save                 F5  render audio (FILE.wav)
  F8      render video (.mp4)  Esc cancel the running render
  F2      play the audio       F9  write the sheet (FILE.pdf)
  F3      evaluation summary   F4  next problem
  Ctrl+Q  quit                 F1  this help

Timeline (one cell per onset: mode symbol, location letter)
  ~ legato  - tenuto  > accent  ^ vertical accent  . staccato  * piston
  o one-third  c center  r rim    top row: bars, tempo; below the lanes:
  dynamics, and with several drums each onset's drum by its number

Gestures: mallet-tip height per hand over the bars the timeline shows;
  yellow columns are the scheduled impacts."""


class HelpScreen(_TextScreen):
    """Keys and the legend of the timeline and gesture panels."""

    BINDINGS = [Binding("escape,q,enter,f1", "close", "Close")]

    def body(self) -> ComposeResult:
        yield Static(HELP_TEXT, id="summary-text")
