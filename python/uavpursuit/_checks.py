"""Argument checks shared by the Python API: the CLI's rules, one ValueError instead of a pybind cast error."""
from __future__ import annotations

import numpy as np


def seed(value, what: str = "seed") -> int:
    """A seed as the CLI's --seed takes it: a whole number in [0, 2**64)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= int(value) < 2**64:
        raise ValueError(f"{what} {value!r}: must be a whole number in [0, 2**64)")
    return int(value)
