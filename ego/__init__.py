"""The interface of everything that decides for the EV.

`ego.policy` (Policy, Decision, Traits), `ego.scene` (the Scene a policy
reads), `ego.twin` (a copy of a scene to perceive or to simulate ahead) and
`ego.behaviours` (what a decision can ask an actor to do). The
simulator (`repro`) and the baselines (`baselines`) both build on it; it
imports neither.
"""
