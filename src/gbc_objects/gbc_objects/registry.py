"""The registry of object families and the seeded proportions each one draws from."""

from __future__ import annotations

import zlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gbc_objects.assemble import NamedParts
from gbc_objects.parts import Resolution


class Proportions:
    """Seeded draws of an object's dimensions; the same (name, seed) gives the same draws.

    A builder is called once per resolution tried, so it makes its draws in a fixed order
    that does not depend on the resolution.
    """

    def __init__(self, name: str, seed: int) -> None:
        self._rng = np.random.default_rng([zlib.crc32(name.encode()), int(seed)])

    def __call__(self, low: float, high: float) -> float:
        """A dimension drawn uniformly in [low, high]."""
        return float(self._rng.uniform(low, high))


Builder = Callable[[Proportions, Resolution], NamedParts]


@dataclass(frozen=True)
class Family:
    """One kind of object: how to build it, which parts it has, which part is grasped."""

    name: str
    build: Builder
    handle_parts: tuple[str, ...]
    why: str  # why people grasp it there (paper section 3.1)


FAMILIES: dict[str, Family] = {}


def family(name: str, handle: tuple[str, ...], why: str) -> Callable[[Builder], Builder]:
    """Decorator registering a builder under `name`."""

    def register(build: Builder) -> Builder:
        FAMILIES[name] = Family(name, build, handle, why)
        return build

    return register
