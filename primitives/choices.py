"""Targets that say exactly how to perturb a region: which brick, which way.

The thesis' spread and tumble choose their brick and directions by rule
(:mod:`primitives.directions`). A planner that compares perturbations first
(``choose_perturbation`` in :mod:`bt_clutter.tasks.sorting`) hands the
primitive one of these as its target instead; the primitive then pushes
exactly that, with the same geometry as its own rule would::

    plan = spread.plan(belief, SpreadChoice(region, brick=4, pushes=(("y", -1),)), SpreadParams())
    plan = tumble.plan(belief, TumbleChoice(region, axis="x", sign=+1), TumbleParams())
"""

from __future__ import annotations

from dataclasses import dataclass

from bt_clutter.beliefs.table import Region


@dataclass(frozen=True)
class SpreadChoice:
    """Push ``brick`` of ``region`` along each ``(axis, sign)`` in turn."""

    region: Region
    brick: int
    pushes: tuple[tuple[str, int], ...]

    def describe(self) -> str:
        moves = ", ".join(f"{'+' if s > 0 else '-'}{a}" for a, s in self.pushes)
        return f"spread brick {self.brick} of region {self.region.id}: {moves}"


@dataclass(frozen=True)
class TumbleChoice:
    """Sweep through the top of ``region``'s pile along ``axis`` towards ``sign``."""

    region: Region
    axis: str
    sign: int

    def describe(self) -> str:
        return f"tumble region {self.region.id} along {'+' if self.sign > 0 else '-'}{self.axis}"
