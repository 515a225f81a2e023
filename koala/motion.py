"""From the paper's motor variables (Rot, Trans) to the Koala's wheel speeds.

``Rot`` is -1 (turn left, counter-clockwise), 0, or +1 (turn right,
clockwise); ``Trans`` is a speed in speed units. The wheels get

    left  = trans + rot * rot_gain
    right = trans - rot * rot_gain

A speed unit is :data:`SPEED_UNIT_MPS` metres per second (3 mm/s, so that
Trans = 20 is the paper's "roughly 6 cm/s"; K-Team gives 4.5 mm/s per unit for
some Koala models, pass ``speed_unit=0.0045`` to the simulator for that).

With the effective wheel base of 0.30 m, ``rot_gain = 29`` turns in place at
``2 * 29 * 0.003 / 0.30 = 0.58 rad/s`` (33°/s): 30° in 0.9 s, so that from
Dir = 0 a Rot = -1 for 900 ms lands most probably in Dir = 1, as in the
paper's Fig. 4.
"""

from __future__ import annotations

from typing import Final

SPEED_UNIT_MPS: Final = 0.003
DEFAULT_ROT_GAIN: Final = 29
ROT_VALUES: Final = (-1, 0, 1)


def wheel_speeds(rot: int, translation: int = 0, rot_gain: int = DEFAULT_ROT_GAIN) -> tuple[int, int]:
    """The (left, right) wheel speeds, in speed units, for ``Rot`` and ``Trans``.

    :param rot: the rotation: -1 (left), 0 or +1 (right).
    :param translation: the forward speed, in speed units.
    :param rot_gain: the speed units one unit of Rot adds to one wheel and takes from the other.
    :returns: the (left, right) speeds.
    :raises ValueError: if ``rot`` is not -1, 0 or 1, or ``translation`` or ``rot_gain`` is not a (non-negative)
        integer.

    >>> wheel_speeds(-1)
    (-29, 29)
    >>> wheel_speeds(1, translation=20)
    (49, -9)
    """
    if rot not in ROT_VALUES:
        raise ValueError(f"rot must be -1, 0 or +1, got {rot!r}")
    if isinstance(translation, bool) or not isinstance(translation, int):
        raise ValueError(f"translation must be an integer number of speed units, got {translation!r}")
    if isinstance(rot_gain, bool) or not isinstance(rot_gain, int) or rot_gain < 0:
        raise ValueError(f"rot_gain must be a non-negative integer, got {rot_gain!r}")
    return translation + rot * rot_gain, translation - rot * rot_gain


def turn_rate(left: float, right: float, *, wheel_base: float = 0.30, speed_unit: float = SPEED_UNIT_MPS) -> float:
    """Counter-clockwise turn rate (rad/s) of a differential drive at these wheel speeds.

    :param left: the left wheel's speed, in speed units.
    :param right: the right wheel's speed.
    :param wheel_base: the distance between the wheels, in metres.
    :param speed_unit: metres per second per speed unit.
    :returns: the turn rate, in radians per second.
    :raises: nothing.
    """
    return (right - left) * speed_unit / wheel_base
