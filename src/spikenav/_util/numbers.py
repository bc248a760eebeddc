"""What counts as a number in a setting read from a file or a call."""

from __future__ import annotations

import math


def is_finite_number(v: object) -> bool:
    """True for a finite ``int`` or ``float`` (numpy floats too); False for bools, NaN, inf and the rest.

    Examples
    --------
    >>> from spikenav._util.numbers import is_finite_number
    >>> is_finite_number(2), is_finite_number(float("nan")), is_finite_number(True)
    (True, False, False)
    """
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
