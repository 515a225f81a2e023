"""``python -m koala``: the ``koala`` command (:func:`koala.cli.main`)."""

import sys

from koala.cli import main

if __name__ == "__main__":
    sys.exit(main())
