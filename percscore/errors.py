"""Diagnostics: the one error type a user ever sees, and how it is printed.

Every problem with user input becomes a :class:`Diagnostic` carrying a position, and is
raised inside a :class:`PercscoreError`.  The CLI prints them as
``FILE:LINE:COL: error: message`` followed by the source line, a caret and a hint, and
exits with status 1 (DESIGN.md §4).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Diagnostic:
    """A positioned message. ``line``/``col`` are 1-based; 0 means "no position"."""

    file: str
    line: int
    col: int
    message: str
    severity: str = "error"  # "error" | "warning"
    hint: str | None = None
    source_line: str | None = None  # the offending line's text, for the caret
    end_col: int | None = None  # 1-based, exclusive; for a ^~~~ underline

    def format(self) -> str:
        """Render as the compiler-style text block (no trailing newline)."""
        where = self.file or "percscore"
        if self.line:
            where += f":{self.line}:{self.col or 1}"
        out = [f"{where}: {self.severity}: {self.message}"]
        if self.source_line is not None and self.line:
            text = self.source_line.rstrip("\n").expandtabs(1)
            if len(text) > 200:  # keep a 50 MB one-line file from flooding the terminal
                start = max(0, (self.col or 1) - 80)
                text = text[start:start + 160]
                col = (self.col or 1) - start
            else:
                col = self.col or 1
            out.append(f"    {text}")
            width = max(1, (self.end_col or col + 1) - col)
            out.append("    " + " " * (col - 1) + "^" + "~" * (width - 1))
        if self.hint:
            out.append(f"    hint: {self.hint}")
        return "\n".join(out)


class PercscoreError(Exception):
    """Bad user input: one or more diagnostics.  The only exception the CLI expects."""

    def __init__(self, diagnostics: "list[Diagnostic] | Diagnostic | str", *, file: str = "") -> None:
        if isinstance(diagnostics, str):
            diagnostics = [Diagnostic(file=file, line=0, col=0, message=diagnostics)]
        elif isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: list[Diagnostic] = list(diagnostics)
        super().__init__("\n".join(d.format() for d in self.diagnostics))

    def format(self) -> str:
        return "\n".join(d.format() for d in self.diagnostics)
