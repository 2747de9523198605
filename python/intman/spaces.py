"""Spaces of intman's environments, in Gymnasium's terms without depending on
it (Debian ships no gymnasium): a Box of bounds, shape and dtype, and a Dict
of named spaces. Each has sample(rng) and contains(x); a Gymnasium user can
rebuild gymnasium.spaces.Box(low, high, shape, dtype) from one."""

import numpy as np

__all__ = ["Box", "Dict"]


class Box:
    """Values of `shape` and `dtype` with low <= x <= high elementwise
    (low, high: scalars or arrays of `shape`; +-inf: unbounded)."""

    def __init__(self, low, high, shape, dtype=np.float32):
        self.shape = tuple(int(n) for n in shape)
        self.dtype = np.dtype(dtype)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low must be <= high")

    def sample(self, rng=None):
        """A value drawn with `rng` (a numpy.random.Generator, or a seed):
        uniform where both bounds are finite, else from an exponential or a
        normal distribution; integers uniform in [low, high]."""
        rng = np.random.default_rng(rng) if not isinstance(rng, np.random.Generator) else rng
        if self.dtype.kind in "iub":
            return rng.integers(self.low, self.high, size=self.shape, endpoint=True,
                                dtype=self.dtype)
        low, high = self.low.astype(np.float64), self.high.astype(np.float64)
        lo, hi = np.isfinite(low), np.isfinite(high)
        x = rng.normal(size=self.shape)
        both = lo & hi
        x[both] = rng.uniform(low[both], high[both])
        only_low, only_high = lo & ~hi, ~lo & hi
        x[only_low] = low[only_low] + rng.exponential(size=int(only_low.sum()))
        x[only_high] = high[only_high] - rng.exponential(size=int(only_high.sum()))
        return x.astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        if x.shape != self.shape or not np.can_cast(x.dtype, self.dtype, "same_kind"):
            return False
        return bool(np.all(x >= self.low) and np.all(x <= self.high))

    __contains__ = contains

    def __repr__(self):
        bounds = lambda a: a.flat[0] if np.all(a == a.flat[0]) else "array"  # noqa: E731
        return (f"Box({bounds(self.low)}, {bounds(self.high)}, {self.shape}, "
                f"{self.dtype.name})")

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape
                and self.dtype == other.dtype and np.array_equal(self.low, other.low)
                and np.array_equal(self.high, other.high))


class Dict:
    """Named spaces: a value is a dict with a value of each."""

    def __init__(self, spaces):
        self.spaces = dict(spaces)

    def __getitem__(self, key):
        return self.spaces[key]

    def keys(self):
        return self.spaces.keys()

    def items(self):
        return self.spaces.items()

    def sample(self, rng=None):
        rng = np.random.default_rng(rng) if not isinstance(rng, np.random.Generator) else rng
        return {k: s.sample(rng) for k, s in self.spaces.items()}

    def contains(self, x):
        return (isinstance(x, dict) and set(x) == set(self.spaces)
                and all(s.contains(x[k]) for k, s in self.spaces.items()))

    __contains__ = contains

    def __repr__(self):
        return "Dict(" + ", ".join(f"{k}: {s!r}" for k, s in self.spaces.items()) + ")"
