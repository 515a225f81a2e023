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
    """A command: its name and help, how it adds its arguments to a parser, and what runs it.

    ``done_at_return`` says, for the arguments it ran with, whether the command leaves nothing to finish when
    ``run`` returns (no worker processes, clusters, temporary folders or files still open): the console
    script then exits without the interpreter's teardown (:func:`bprog.console.script`). By default, never.
    """

    name: str
    help: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]
    done_at_return: Callable[[argparse.Namespace], bool] = lambda args: False  # noqa: E731 - never, by default
