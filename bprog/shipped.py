"""The files a package ships: bprog's example specs and their data and its tour notebook (koala's specs too).

In the repository they live where the docs name them (``specs/examples/``, ``specs/koala/``,
``docs/notebooks/``). A wheel carries them as package data, mapped by ``setup.py`` into the packages
(``bprog/_examples/``, ``bprog/_notebooks/``, ``koala/_specs/``); they are found with
:mod:`importlib.resources`. In a checkout (an editable install) the package folder holds no such data, and the
same names resolve to the repository's own files, so an edit to a spec is seen at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

__all__ = ["EXAMPLES", "NOTEBOOKS", "Shipped"]


@dataclass(frozen=True)
class Shipped:
    """A folder of files a package ships.

    Args:
        package: the importable package that carries the folder as package data (``"bprog"``).
        data: the folder's name inside that package in a wheel (``"_examples"``).
        checkout: the same folder's path in the repository, relative to its root (``"specs/examples"``).
    """

    package: str
    data: str
    checkout: str

    def folder(self) -> Path:
        """The folder: the package data when the package carries it, else the repository's.

        Returns:
            The folder's real path (links resolved). It may not exist: an installation that lost its data gives
            the checkout's path, and the first file read from it names the missing file.

        Raises:
            ModuleNotFoundError: if :attr:`package` cannot be imported.
        """
        root = files(self.package)
        packaged = root / self.data
        if isinstance(packaged, Path) and packaged.is_dir():
            return packaged.resolve()
        return (Path(str(root)).parent / self.checkout).resolve()


EXAMPLES = Shipped("bprog", "_examples", "specs/examples")
NOTEBOOKS = Shipped("bprog", "_notebooks", "docs/notebooks")
