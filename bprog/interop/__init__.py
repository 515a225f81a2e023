"""Bayesian networks in and out: pgmpy, pyAgrum and the files they read.

Needs the optional extra (``pip install 'bprog[interop]'``). Importing this
package imports neither library: each function imports what it needs when
called, and says how to install it if it is missing. For example::

    from bprog.interop import example_network, to_pyagrum
    from bprog.api import load_any

    program = load_any(example_network("asia"))  # pgmpy's asia.bif.gz
    program.ask("P(lung | smoke=yes)")["yes"]     # 0.1
    bn = to_pyagrum(program)
"""

from .examples import example_network, example_networks
from .files import load_compressed, load_network
from .libraries import MissingExtra
from .networks import Node
from .pgmpy_bridge import from_pgmpy, to_pgmpy
from .pyagrum_bridge import from_pyagrum, to_pyagrum

__all__ = [
    "MissingExtra", "Node", "example_network", "example_networks", "from_pgmpy", "from_pyagrum",
    "load_compressed", "load_network", "to_pgmpy", "to_pyagrum",
]
