"""The `fast` engine: highway-env's models with their per-step arithmetic on
floats (`lanes`, `vehicles`): the same episodes as the `highway-env` engine
(`protocol.engine`, `repro.config.ENGINES`).

`adopt(scene)` turns a scene a scenario has just built into one on the fast
lanes and vehicle classes; the episode loop, the behaviours, the policies and
the scenarios run unchanged on it.
"""

from __future__ import annotations

import functools

from repro.engine.fast.lanes import fast_network
from repro.engine.fast.vehicles import FAST_CLASSES
from repro.scenarios import Scene


@functools.cache
def _network(scenario_class: type):
    return fast_network(scenario_class.make_network())


def adopt(scene: Scene) -> Scene:
    """`scene` moved, in place, onto the fast lanes and vehicle classes."""
    road = scene.road
    network = _network(type(scene.scenario))
    road.network = network
    road.__class__ = FAST_CLASSES.get(type(road), type(road))
    for thing in [*road.vehicles, *road.objects]:
        thing.__class__ = FAST_CLASSES.get(type(thing), type(thing))
        if thing.lane_index is not None:
            thing.lane = network.get_lane(thing.lane_index)
    return scene
