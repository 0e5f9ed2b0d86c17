"""highway-env's rectangle collision test, answered early when the answer is sure.

`RoadObject._is_colliding` runs a separating-axis test (`utils.are_polygons_
intersecting`) on the two rectangles and on their sweep over one step; a pair
changes nothing when neither intersects. `clearly_apart` runs the same test
on floats, over the same four axes (the rectangles' edge normals), and says
"apart" only when some axis separates the rectangles and some axis separates
the sweep by more than `MARGIN_M`: far above the rounding by which the two
computations can differ, so highway-env's test then finds both apart too.
Anything closer is left to highway-env's own test.
"""

from __future__ import annotations

import math

MARGIN_M = 1e-6  # separation beyond any rounding difference of the two computations


def clearly_apart(a, b, dt: float) -> bool:
    """Whether highway-env's test is sure to find `a` and `b` neither
    intersecting nor about to intersect in `dt` (both moving at their velocity)."""
    (ax, ay), (bx, by) = a.position.tolist(), b.position.tolist()
    ca, sa = math.cos(a.heading), math.sin(a.heading)
    cb, sb = math.cos(b.heading), math.sin(b.heading)
    # a's displacement relative to b's over the step
    dx = (a.speed * ca - b.speed * cb) * dt
    dy = (a.speed * sa - b.speed * sb) * dt
    separated = swept_separated = False
    for ux, uy in ((ca, sa), (-sa, ca), (cb, sb), (-sb, cb)):
        half_a = _half_extent(a, ux * ca + uy * sa, uy * ca - ux * sa)
        half_b = _half_extent(b, ux * cb + uy * sb, uy * cb - ux * sb)
        centres = (ax - bx) * ux + (ay - by) * uy  # a's centre minus b's
        gap = abs(centres) - half_a - half_b
        separated = separated or gap > MARGIN_M
        sweep = dx * ux + dy * uy  # a's interval grows by it on its side
        low = centres - half_a + min(sweep, 0.0)
        high = centres + half_a + max(sweep, 0.0)
        swept_gap = max(-half_b - high, low - half_b)
        swept_separated = swept_separated or swept_gap > MARGIN_M
        if separated and swept_separated:
            return True
    return False


def _half_extent(thing, along: float, across: float) -> float:
    """Half the length of `thing`'s rectangle projected on an axis at
    cosines `along` (its heading) and `across` (its left) to it."""
    return thing.LENGTH / 2 * abs(along) + thing.WIDTH / 2 * abs(across)
