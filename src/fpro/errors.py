"""Project exceptions: user mistakes become one-line messages, never tracebacks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

_UNSET: Any = object()


class FproError(Exception):
    """Base class of every error a user can cause; the CLI prints it on one line."""


#: Longest value an error message quotes in full; longer ones (a whole list of pipes
#: under a misspelt key) are cut, so the message stays one readable line.
MAX_VALUE_CHARS = 120


def _short_repr(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= MAX_VALUE_CHARS else text[:MAX_VALUE_CHARS] + " ..."


class InputError(FproError):
    """Bad user input. The message names the file, the field path and the offending value.

    >>> str(InputError("must be > 0", file="p.json", field="diameter", value=-1.0))
    'p.json: diameter = -1.0: must be > 0'
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        field: str | None = None,
        value: Any = _UNSET,
    ) -> None:
        self.reason = message
        self.file = None if file is None else str(file)
        self.field = field
        self.value = value
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.file:
            where.append(self.file)
        value = _short_repr(self.value)
        if self.field is not None:
            where.append(self.field if self.value is _UNSET else f"{self.field} = {value}")
        elif self.value is not _UNSET:
            where.append(value)
        return ": ".join([*where, self.reason])

    def with_file(self, file: str | Path) -> InputError:
        """The same error, attributed to ``file`` (for errors raised below the loader)."""
        return InputError(self.reason, file=file, field=self.field, value=self.value)
