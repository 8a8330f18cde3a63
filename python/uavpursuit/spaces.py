"""Box spaces: gymnasium.spaces.Box when gymnasium is importable, else a minimal Box with the same attributes
(shape, dtype, low, high, sample, contains, seed) -- gymnasium and pettingzoo are not Debian packages."""
from __future__ import annotations

import numpy as np

try:  # pragma: no cover - depends on the machine
    from gymnasium.spaces import Box as _GymBox
except ImportError:  # pragma: no cover
    _GymBox = None


class _MinimalBox:
    """A box [low, high] of `shape` and `dtype` (gymnasium.spaces.Box's attributes and methods used here)."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        self.dtype = np.dtype(dtype)
        if shape is None:
            shape = np.shape(low) if np.ndim(low) else np.shape(high)
        self.shape = tuple(int(s) for s in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low must be <= high")
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    @property
    def np_random(self):
        return self._rng

    def sample(self):
        """Uniform in a bounded box; normal where a side is unbounded (as gymnasium samples)."""
        lo, hi = self.low.astype(np.float64), self.high.astype(np.float64)
        bounded = np.isfinite(lo) & np.isfinite(hi)
        out = self._rng.normal(size=self.shape)
        u = self._rng.uniform(size=self.shape)
        out = np.where(bounded, lo + u * (np.where(bounded, hi, 1) - np.where(bounded, lo, 0)), out)
        out = np.where(~bounded & np.isfinite(lo), lo + self._rng.exponential(size=self.shape), out)
        out = np.where(~bounded & np.isfinite(hi) & ~np.isfinite(lo), hi - self._rng.exponential(size=self.shape), out)
        return out.astype(self.dtype)

    def contains(self, x) -> bool:
        x = np.asarray(x)
        if x.shape != self.shape or not np.can_cast(x.dtype, self.dtype):
            return False
        return bool(np.all(x >= self.low) and np.all(x <= self.high))

    __contains__ = contains

    def __eq__(self, other):
        return (isinstance(other, _MinimalBox) and self.shape == other.shape and self.dtype == other.dtype
                and np.array_equal(self.low, other.low) and np.array_equal(self.high, other.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


Box = _GymBox if _GymBox is not None else _MinimalBox
USING_GYMNASIUM = _GymBox is not None


def action_box(shape=(3,)):
    """Per-pursuer action: heading offset, flight-path angle, speed, each in [-1, 1] (docs/design.md "Action")."""
    return Box(low=-1.0, high=1.0, shape=shape, dtype=np.float32)


def observation_box(obs_dim, shape=None):
    """Per-pursuer observation (docs/design.md "Observation"): normalised features, unbounded (positions leave
    the arena, relative velocities exceed v_max)."""
    return Box(low=-np.inf, high=np.inf, shape=shape or (obs_dim,), dtype=np.float32)
