"""What a world offers the executive, whatever it simulates.

A world (the pybullet tabletop, the grid) owns a :class:`~bt_clutter.clock.SimClock`,
a ``robot`` that primitives drive, and sensors that ``observe`` reads. Ground
truth lives behind ``metrics`` only: trees and primitives never see it.

Worlds are created by factories registered with
:func:`bt_clutter.registry.register_world`::

    @register_world("grid", params={"rows": Param(int, 3)})
    def make_grid(scene: str | None, seed: int, gui: bool = False, **params) -> World: ...
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from bt_clutter.clock import SimClock


@runtime_checkable
class World(Protocol):
    clock: SimClock
    robot: Any

    def observe(self) -> Any:
        """Raw sensor data (a camera frame, a grid view); perception turns it into a belief."""
        ...

    def metrics(self) -> dict[str, Any]:
        """Ground-truth task metrics for the run summary (never used to decide)."""
        ...

    def log_to(self, recorder: Any) -> None:
        """Log the world's current state (camera, poses) to a recorder."""
        ...

    def close(self) -> None: ...
