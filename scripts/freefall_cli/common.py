"""Helpers shared by the subcommands."""

from __future__ import annotations

import os
from pathlib import Path


class CliError(Exception):
    """A user error: printed as one line naming what is wrong, exit status 2."""


def output_dir(path: str | Path, flag: str) -> Path:
    """``path`` as a directory the command can write into (created if needed); CliError naming ``flag``."""
    directory = Path(path)
    _writable(directory, f"{flag} {directory}", "the directory")
    return directory


def output_file(path: str | Path, flag: str) -> Path:
    """``path`` as a file the command can write (its directory created if needed); CliError naming ``flag`` and
    the file."""
    file = Path(path)
    if file.is_dir():
        raise CliError(f"{flag} {file}: is a directory; give a file name")
    _writable(file.parent, f"{flag} {file}", f"its directory {file.parent}")
    return file


def _writable(directory: Path, label: str, what: str) -> None:
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise CliError(f"{label}: cannot create {what} ({err.strerror})") from None
    if not os.access(directory, os.W_OK):
        raise CliError(f"{label}: {what} is not writable")


def repo_root() -> Path:
    """The rig's checkout (set by setup/env.sh)."""
    return Path(os.environ["FREEFALL_ROOT"])
