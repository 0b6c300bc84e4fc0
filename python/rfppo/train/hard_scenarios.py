"""Hard-scenario replay (docs/model.md 6.7): the training scenarios that were hard lately,
which the rfppo env replays with probability ``TrainConfig.hard_replay_probability`` instead of
drawing a fresh seed — after prioritized level replay (Jiang, Grefenstette and Rocktäschel,
ICML 2021), with the simplest score: hard or not.

An episode is *hard* when it did not reach the goal or the safety filter had to replace any of its
steps: trained behind the filter (shielded training, docs/model.md 6.5), the flights the bare policy
would lose mostly end well because the filter stepped in, so the failures alone miss them.
The list holds the seeds of the most recent hard episodes, each once, the most recent last, at
most ``capacity``; a seed whose episode then reaches the goal unaided leaves it.
It is part of the training checkpoint, so a resumed run replays what the uninterrupted one would.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any, Iterable

REACHED_GOAL = 1  # FlightStatus::ReachedGoal (rfppo.envs.EpisodeStatus.REACHED_GOAL)


class HardScenarios:
    """The seeds of recently failed training episodes, oldest first."""

    def __init__(self, capacity: int):
        if int(capacity) < 1:
            raise ValueError(f"the hard-scenario list needs a capacity >= 1, got {capacity}")
        self.capacity = int(capacity)
        self._seeds: OrderedDict[int, None] = OrderedDict()

    @property
    def seeds(self) -> list[int]:
        return list(self._seeds)

    def __len__(self) -> int:
        return len(self._seeds)

    def update(self, episodes: Iterable[dict[str, Any]]) -> bool:
        """Takes in the ended episodes ({"status", "seed"} each and "filtered", the steps the safety
        filter replaced, when it flew; in the order they ended); returns whether the list changed."""
        before = list(self._seeds)
        for ep in episodes:
            if "seed" not in ep or "status" not in ep:
                raise ValueError(f"an ended episode without its seed and status: {ep!r}")
            seed = int(ep["seed"])
            self._seeds.pop(seed, None)  # solved: it leaves; hard again: it moves to the end
            if int(ep["status"]) != REACHED_GOAL or int(ep.get("filtered", 0)) > 0:
                self._seeds[seed] = None
                while len(self._seeds) > self.capacity:
                    self._seeds.popitem(last=False)
        return list(self._seeds) != before

    def state(self) -> list[int]:
        return list(self._seeds)

    def load(self, seeds: Iterable[int]) -> None:
        seeds = [int(s) for s in seeds]
        if len(set(seeds)) != len(seeds) or len(seeds) > self.capacity:
            raise ValueError(f"a saved hard-scenario list of {len(seeds)} seeds is not a list of at most "
                             f"{self.capacity} distinct seeds")
        self._seeds = OrderedDict((s, None) for s in seeds)
