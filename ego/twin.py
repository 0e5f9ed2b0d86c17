"""A copy of a scene to change freely: the scene as perceived, or simulated ahead.

`twin(scene)` is `copy.deepcopy(scene)` but for what an episode never
changes, which the copy shares: the road network, its lanes and the scenario.
The road's random generator is copied as it stands, but built only if the
copy draws from it (`RandomStateCopy`): copying a `RandomState` costs more than
the rest of the scene, and most copies never draw.
"""

from __future__ import annotations

import copy
import weakref

import numpy as np

from ego.scene import Scene

_LANES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def twin(scene: Scene) -> Scene:
    """A deep copy of `scene` sharing its network, lanes and scenario."""
    road = scene.road
    network = road.network
    if network not in _LANES:
        _LANES[network] = {
            id(lane): lane
            for roads in network.graph.values()
            for lanes in roads.values()
            for lane in lanes
        }
    memo = {id(network): network, id(scene.scenario): scene.scenario}
    memo.update(_LANES[network])
    rng = getattr(road, "np_random", None)
    if isinstance(rng, np.random.RandomState):
        memo[id(rng)] = RandomStateCopy(rng)
    return copy.deepcopy(scene, memo)


class RandomStateCopy:
    """A `numpy.random.RandomState` in the state `rng` has now, built when
    first used: it then draws what a copy made now would draw, whatever
    `rng` draws meanwhile."""

    def __init__(self, rng: np.random.RandomState):
        self._state = rng.get_state()
        self._rng: np.random.RandomState | None = None

    def __getattr__(self, name: str):
        if name.startswith("__") or name in ("_state", "_rng"):
            raise AttributeError(name)
        if self._rng is None:
            self._rng = np.random.RandomState()
            self._rng.set_state(self._state)
        return getattr(self._rng, name)
