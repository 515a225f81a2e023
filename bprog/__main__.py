"""``python -m bprog``: the ``bprog`` command (:func:`bprog.console.script`)."""

from bprog.console import script

if __name__ == "__main__":
    script()
