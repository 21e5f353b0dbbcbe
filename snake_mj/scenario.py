"""A resolved scenario: the data a run is made from, and where it came from.

A leaf module: :mod:`snake_mj.scenarios` loads and validates a catalogue name or a file into a
:class:`Scenario`; the builder (:mod:`snake_mj.build`) and the robot kinds' specs read its keys.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass
class Scenario:
    """A fully resolved scenario (the nested TOML tree) and where it came from."""

    data: dict[str, Any]
    source: str

    @property
    def name(self) -> str:
        return str(self.data["name"])

    @property
    def robot_kind(self) -> str:
        return str(self.data["robot"]["kind"])

    @property
    def engines(self) -> list[str]:
        return list(self.data["engines"])

    @property
    def description(self) -> str:
        return str(self.data["description"])

    @property
    def controller_kind(self) -> str:
        return str(self.data["controller"]["kind"])

    def __getitem__(self, key: str) -> Any:
        return self.data[key]

    def to_toml(self) -> str:
        """TOML text of the resolved scenario (every default filled in)."""
        import tomli_w

        return tomli_w.dumps(self.data)


__all__ = ["Scenario"]
