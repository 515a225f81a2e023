"""CLI commands: one module each, exposing ``COMMAND`` (a :class:`Command`).

Each module exposes ``COMMAND``; :data:`bprog.cli.COMMAND_MODULES` lists them (adding a command is adding it there).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Command:
    name: str
    help: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]
