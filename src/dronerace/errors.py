"""User-facing errors. The CLI prints their message (no traceback) and exits with status 2."""

from __future__ import annotations


class DroneraceError(Exception):
    """A problem the user can fix: bad input, bad file, missing checkpoint."""


class ConfigError(DroneraceError):
    """An invalid configuration or data file; the message names the file, the field and the allowed range."""
