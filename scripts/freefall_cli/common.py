"""Helpers shared by the subcommands."""

from __future__ import annotations

import os
from pathlib import Path


class CliError(Exception):
    """A user error: printed as one line naming what is wrong, exit status 2."""


def repo_root() -> Path:
    """The rig's checkout (set by setup/env.sh)."""
    return Path(os.environ["FREEFALL_ROOT"])
