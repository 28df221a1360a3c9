"""The one Markdown table writer of the package's reports."""

from __future__ import annotations

from collections.abc import Iterable, Sequence


def table(head: Sequence[str], rows: Iterable[Sequence[str]], escape_head: bool = False) -> str:
    """A Markdown table, without a trailing newline: ``| a | b |``, ``|---|---|``, one line per
    row. ``escape_head`` escapes a literal ``|`` in the header cells (as in "max|e|", which would
    split a cell)."""
    head = [h.replace("|", "\\|") for h in head] if escape_head else list(head)
    out = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)
