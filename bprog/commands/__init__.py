"""CLI commands: one module each, exposing ``COMMAND`` (a :class:`Command`).

:data:`bprog.cli.COMMAND_NAMES` lists them and :func:`bprog.cli.command` imports the one that runs (adding a
command is adding it to both).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Command:
    """A command: its name and help, how it adds its arguments to a parser, and what runs it."""

    name: str
    help: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]
