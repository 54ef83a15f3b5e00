"""Box: the part of Gymnasium's spaces.Box that SimEnv uses, for when
gymnasium is not installed (SimEnv uses gymnasium.spaces.Box when it is)."""
import numpy as np


class Box:
    """A box in R^n: `shape`, `low`, `high` (arrays of that shape), `dtype`.

    sample() draws uniformly where both bounds are finite, from a normal
    distribution where neither is, and from a shifted exponential where only
    one is, as Gymnasium does.
    """

    def __init__(self, low, high, shape, dtype=np.float64, seed=None):
        self.shape = tuple(int(n) for n in shape)
        self.dtype = np.dtype(dtype)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        if np.any(self.low > self.high):
            raise ValueError("Box: low must not exceed high")
        self._rng = np.random.default_rng(seed)

    @property
    def np_random(self):
        return self._rng

    def seed(self, seed=None):
        """Reseeds sample(); returns [seed] as Gymnasium does."""
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self):
        low_finite = np.isfinite(self.low)
        high_finite = np.isfinite(self.high)
        x = np.empty(self.shape, dtype=np.float64)
        both = low_finite & high_finite
        x[both] = self._rng.uniform(self.low[both], self.high[both])
        neither = ~low_finite & ~high_finite
        x[neither] = self._rng.normal(size=int(np.count_nonzero(neither)))
        only_low = low_finite & ~high_finite
        x[only_low] = self.low[only_low] + self._rng.exponential(size=int(np.count_nonzero(only_low)))
        only_high = ~low_finite & high_finite
        x[only_high] = self.high[only_high] - self._rng.exponential(size=int(np.count_nonzero(only_high)))
        return x.astype(self.dtype)

    def contains(self, x):
        try:
            a = np.asarray(x, dtype=self.dtype)
        except (TypeError, ValueError):
            return False
        return a.shape == self.shape and bool(np.all(a >= self.low) and np.all(a <= self.high))

    def __contains__(self, x):
        return self.contains(x)

    def is_bounded(self, manner="both"):
        below = bool(np.all(np.isfinite(self.low)))
        above = bool(np.all(np.isfinite(self.high)))
        if manner == "both":
            return below and above
        if manner == "below":
            return below
        if manner == "above":
            return above
        raise ValueError("manner must be 'both', 'below' or 'above', not %r" % (manner,))

    def __repr__(self):
        return "Box(%s, %s, %s, %s)" % (self.low.min(), self.high.max(), self.shape, self.dtype)
