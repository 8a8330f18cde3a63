"""Argument checks shared by the Python API: the CLI's rules, one ValueError instead of a pybind cast error."""
from __future__ import annotations

import numpy as np


def seed(value, what: str = "seed") -> int:
    """A seed as the CLI's --seed takes it: a whole number in [0, 2**64)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= int(value) < 2**64:
        raise ValueError(f"{what} {value!r}: must be a whole number in [0, 2**64)")
    return int(value)


def count(value, what: str, lo: int = 0) -> int:
    """A count or an index: a whole number (not a bool, not a float) >= lo."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) < lo:
        raise ValueError(f"{what} {value!r}: must be a whole number >= {lo}")
    return int(value)


def flag(value, what: str) -> bool:
    """A switch: True or False (a NumPy bool too), not a string or a number."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{what} {value!r}: must be True or False")
    return bool(value)
