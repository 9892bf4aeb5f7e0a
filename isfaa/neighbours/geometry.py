"""Minimum-image separation shared by every pair loop."""
import numba as nb


@nb.njit(cache=True, inline="always")
def min_image(dx: float, period: float) -> float:
    """Separation along one axis under the minimum-image convention (period 0 = open).

    Positions on periodic axes are kept inside the box, so |dx| < period and a single
    shift suffices (cheaper than ``round``).
    """
    if period > 0.0:
        half = 0.5 * period
        if dx > half:
            dx -= period
        elif dx < -half:
            dx += period
    return dx


@nb.njit(cache=True, inline="always")
def separation(pos, i, j, periods, dx):
    """Fill dx = r_i - r_j (minimum image) and return |r_ij|^2."""
    r2 = 0.0
    for a in range(pos.shape[1]):
        d = min_image(pos[i, a] - pos[j, a], periods[a])
        dx[a] = d
        r2 += d * d
    return r2
