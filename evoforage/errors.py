"""Errors the command line turns into exit code 2. Light: no third-party imports."""

from __future__ import annotations


class ConfigError(ValueError):
    """A configuration file (or value) is invalid. ``str(err)`` is the user-facing message."""

    def __init__(self, source: str, line: int | None, field: str, message: str):
        self.source, self.line, self.field, self.message = source, line, field, message
        where = f"{source}:{line}" if line is not None else source
        super().__init__(f"{where}: {field}: {message}" if field else f"{where}: {message}")


class StoreError(RuntimeError):
    """The run database does not hold what was asked for."""
