"""highway-env's straight, sine and circular lanes with their per-step queries
in scalar float arithmetic.

Each method performs the same IEEE operations, in the same order, as
highway-env's (`highway_env.road.lane`): its two-element `numpy.dot` and
`numpy.linalg.norm` are a plain `a*c + b*d` on this kind of CPU, and numpy's
float64 sin, cos, tan, arctan, arcsin and arctan2 are libm's, which `math`
calls. Only the cost of building tiny arrays is gone. A lane of another type
is left as it is. The identity is tested (tests/repro/engine/test_fast_engine.py).
"""

from __future__ import annotations

import copy
import math

from highway_env.road.lane import AbstractLane, CircularLane, SineLane, StraightLane
from highway_env.road.road import RoadNetwork

from repro.engine.fast.geometry import LaneTable
from repro.engine.fast.search import LaneSearch

_PI = math.pi
_TAU = 2 * math.pi
VEHICLE_LENGTH = AbstractLane.VEHICLE_LENGTH


def wrap_to_pi(x: float) -> float:
    """`highway_env.utils.wrap_to_pi` on a float."""
    return ((x + _PI) % _TAU) - _PI


def xy(position) -> tuple[float, float]:
    """A 2-D position (an array, or any pair) as two floats."""
    try:
        return position.tolist()
    except AttributeError:
        x, y = position
        return float(x), float(y)


class _Queries(AbstractLane):
    """The queries every lane type shares (`AbstractLane`'s), on floats."""

    length: float
    width: float
    forbidden: bool

    def on_lane(self, position, longitudinal=None, lateral=None, margin=0):
        if longitudinal is None or lateral is None:
            longitudinal, lateral = self.local_coordinates(position)
        return (
            abs(lateral) <= self.width / 2 + margin
            and -VEHICLE_LENGTH <= longitudinal < self.length + VEHICLE_LENGTH
        )

    def is_reachable_from(self, position) -> bool:
        if self.forbidden:
            return False
        longitudinal, lateral = self.local_coordinates(position)
        return (
            abs(lateral) <= 2 * self.width
            and 0 <= longitudinal < self.length + VEHICLE_LENGTH
        )

    def after_end(self, position, longitudinal=None, lateral=None) -> bool:
        if not longitudinal:
            longitudinal, _ = self.local_coordinates(position)
        return longitudinal > self.length - VEHICLE_LENGTH / 2

    def distance(self, position) -> float:
        s, r = self.local_coordinates(position)
        return abs(r) + max(s - self.length, 0) + max(0 - s, 0)

    def distance_with_heading(self, position, heading, heading_weight=1.0):
        if heading is None:
            return self.distance(position)
        s, r = self.local_coordinates(position)
        angle = abs(wrap_to_pi(heading - self.heading_at(s)))
        return abs(r) + max(s - self.length, 0) + max(0 - s, 0) + heading_weight * angle

    def local_angle(self, heading: float, long_offset: float) -> float:
        return wrap_to_pi(heading - self.heading_at(long_offset))

    def width_at(self, longitudinal: float) -> float:
        return self.width


class FastStraightLane(_Queries, StraightLane):
    """`StraightLane` on floats."""

    def _scalars(self) -> None:
        (self._sx, self._sy), (self._ux, self._uy) = (
            self.start.tolist(),
            self.direction.tolist(),
        )
        self._lx, self._ly = self.direction_lateral.tolist()
        self._heading = float(self.heading)

    def local_coordinates(self, position) -> tuple[float, float]:
        try:
            x, y = position.tolist()
        except AttributeError:
            x, y = xy(position)
        dx, dy = x - self._sx, y - self._sy
        return dx * self._ux + dy * self._uy, dx * self._lx + dy * self._ly

    def heading_at(self, longitudinal: float) -> float:
        return self._heading


class FastSineLane(_Queries, SineLane):
    """`SineLane` on floats."""

    _scalars = FastStraightLane._scalars

    def local_coordinates(self, position) -> tuple[float, float]:
        s, r = FastStraightLane.local_coordinates(self, position)
        return s, r - self.amplitude * math.sin(self.pulsation * s + self.phase)

    def heading_at(self, longitudinal: float) -> float:
        return self._heading + math.atan(
            self.amplitude
            * self.pulsation
            * math.cos(self.pulsation * longitudinal + self.phase)
        )


class FastCircularLane(_Queries, CircularLane):
    """`CircularLane` on floats."""

    def _scalars(self) -> None:
        self._cx, self._cy = self.center.tolist()

    def local_coordinates(self, position) -> tuple[float, float]:
        try:
            x, y = position.tolist()
        except AttributeError:
            x, y = xy(position)
        dx, dy = x - self._cx, y - self._cy
        start = self.start_phase
        phi = start + wrap_to_pi(math.atan2(dy, dx) - start)
        r = math.sqrt(dx * dx + dy * dy)
        longitudinal = self.direction * (phi - start) * self.radius
        return longitudinal, self.direction * (self.radius - r)

    def heading_at(self, longitudinal: float) -> float:
        phi = self.direction * longitudinal / self.radius + self.start_phase
        return phi + _PI / 2 * self.direction


FAST_LANES = {
    StraightLane: FastStraightLane,
    SineLane: FastSineLane,
    CircularLane: FastCircularLane,
}


class FastNetwork(RoadNetwork):
    """highway-env's `RoadNetwork` with its lane lookup memoised by index, its
    lanes as one table and its closest-lane search compiled (`table` and
    `search`; None if a lane is of another type than straight, sine and
    circular)."""

    table: LaneTable | None
    search: LaneSearch | None

    def get_lane(self, index):
        try:
            return self._lanes[index]
        except KeyError:
            lane = self._lanes[index] = RoadNetwork.get_lane(self, index)
            return lane


def fast_network(network: RoadNetwork) -> FastNetwork:
    """A copy of `network` whose straight, sine and circular lanes answer on floats.

    `network` must be fresh from highway-env (no instance-level overrides)."""
    fast = copy.deepcopy(network)
    fast.__class__ = FastNetwork
    fast._lanes = {}
    every_lane_fast = True
    for roads in fast.graph.values():
        for lanes in roads.values():
            for lane in lanes:
                kind = FAST_LANES.get(type(lane))
                if kind is None:
                    every_lane_fast = False
                    continue
                lane.__class__ = kind
                lane._scalars()
    fast.table = LaneTable(fast) if every_lane_fast else None
    fast.search = LaneSearch(fast.table, fast.graph) if fast.table else None
    return fast
