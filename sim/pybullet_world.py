"""What the pybullet worlds share: one physics client stepped at a fixed rate with the clock.

:class:`PybulletWorld` is the base of :class:`~bt_clutter.sim.tabletop.TabletopWorld`
and :class:`~bt_clutter.sim.shelf.ShelfWorld`. A world's ``__init__`` sets its
own fields, then calls :meth:`PybulletWorld._open` with its builder, which in
turn calls :meth:`~PybulletWorld._start_physics`, creates its bodies (static ones
with :meth:`~PybulletWorld._floor` and :meth:`~PybulletWorld._box`), its robot
(stepping through :meth:`~PybulletWorld._physics_step`) and camera, and ends with
:meth:`~PybulletWorld._settle` (which parks what :meth:`~PybulletWorld._police` finds
outside the workspace and refuses a scene that :meth:`~PybulletWorld._lost_at_start`
says starts with lost objects)::

    class MyWorld(PybulletWorld):
        def __init__(self, gui=False):
            self._open(gui, self._build)

        def _build(self):
            self._start_physics(solver_iterations=30)
            self.floor = self._floor(0.0)
            ...
            self._settle(0.25)

Nothing here creates a body or sets an engine parameter a world did not ask
for, so each world keeps its own creation order (what makes a run
bit-identical on one machine) and its own parameters.

Depth noise (the world parameter ``depth_noise``, :mod:`bt_clutter.sim.depth_noise`): a
world that calls :meth:`~PybulletWorld._use_depth_noise` gives observations with the
noise of a Kinect-class camera, drawn from the run's ``sensor`` stream (the runner hands
it over with :meth:`~PybulletWorld.seed_sensor`; a world built outside a run draws from
its own seed's ``sensor`` stream). Ground-truth renders stay perfect.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Sequence
from typing import Any, Self

import numpy as np
import pybullet as p

from bt_clutter.beliefs.frames import CameraFrame
from bt_clutter.clock import SimClock
from bt_clutter.seeds import SENSOR, Streams
from bt_clutter.sim.camera import Camera
from bt_clutter.sim.depth_noise import DepthNoise, model_named, noisy_frame
from bt_clutter.sim.panda import PandaRobot

PHYSICS_DT = 1.0 / 240.0
GRAVITY = 9.81  # m/s²
FLOOR_COLOR = (0.55, 0.55, 0.55, 1.0)
FLOOR_VISUAL_HALF = (3.0, 3.0, 0.001)  # the floor's visual slab (half extents, m)
STATIC_FRICTION = 0.5


class PybulletWorld:
    """One pybullet client (``p.DIRECT``, or ``p.GUI`` when asked and a display exists),
    its clock, robot and camera; see the module docstring for the order of building."""

    physics_dt: float = PHYSICS_DT
    robot: PandaRobot
    camera: Camera
    clock: SimClock
    client: int
    gui: bool
    _last_frame: CameraFrame | None = None
    _closed: bool = True
    depth_noise: str = "none"  # the model's name (bt_clutter.sim.depth_noise.MODELS)
    _noise: DepthNoise | None = None
    _sensor_rng: np.random.Generator | None = None

    # ------------------------------------------------------------------ building

    def _open(self, gui: bool, build: Callable[[], None]) -> None:
        """Connect the client and build the world in it; a failed build closes it."""
        use_gui = bool(gui) and bool(os.environ.get("DISPLAY"))
        self.client = p.connect(p.GUI if use_gui else p.DIRECT)
        self.gui = use_gui
        self._closed = False
        try:
            build()
        except BaseException:
            self.close()
            raise

    def _use_depth_noise(self, name: str, seed: int) -> None:
        """Observe through the depth noise ``name`` (``none``: perfect depth); until the
        runner hands over the run's stream, the noise draws from ``Streams(seed)``'s."""
        self._noise = model_named(name)
        self.depth_noise = name
        self._sensor_rng = Streams(seed).generator(SENSOR) if self._noise is not None else None

    def seed_sensor(self, rng: np.random.Generator) -> None:
        """Draw the sensor noise from ``rng`` (the run's ``sensor`` stream) from now on."""
        if self._noise is not None:
            self._sensor_rng = rng

    def _start_physics(self, solver_iterations: int, **engine: Any) -> None:
        """The fixed step, deterministic pair order, ``engine``'s other parameters,
        gravity, and a clock."""
        p.setPhysicsEngineParameter(fixedTimeStep=PHYSICS_DT,
                                    numSolverIterations=solver_iterations,
                                    deterministicOverlappingPairs=1, **engine,
                                    physicsClientId=self.client)
        p.setGravity(0.0, 0.0, -GRAVITY, physicsClientId=self.client)
        self.clock = SimClock()

    def _floor(self, z: float) -> int:
        """A collision plane at height ``z`` drawn as a thin grey slab."""
        cid = self.client
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        plane_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(FLOOR_VISUAL_HALF),
                                        rgbaColor=list(FLOOR_COLOR), physicsClientId=cid)
        return int(p.createMultiBody(0.0, plane, plane_vis, basePosition=[0, 0, z],
                                     physicsClientId=cid))

    def _box(self, half: Sequence[float], pos: Sequence[float], rgba: Sequence[float],
             friction: float = STATIC_FRICTION) -> int:
        """A static box (half extents, centre, colour, lateral friction)."""
        cid = self.client
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(half), physicsClientId=cid)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(half), rgbaColor=list(rgba),
                                  physicsClientId=cid)
        body = p.createMultiBody(0.0, col, vis, basePosition=list(pos), physicsClientId=cid)
        p.changeDynamics(body, -1, lateralFriction=friction, physicsClientId=cid)
        return int(body)

    def _settle(self, seconds: float) -> None:
        """Let the scene settle for ``seconds`` (the clock does not run), police it, and
        start the episode's clock at 0."""
        for _ in range(max(0, round(seconds / PHYSICS_DT))):
            p.stepSimulation(physicsClientId=self.client)
        self._police()
        lost = self._lost_at_start()
        if lost:  # an episode that starts with lost objects could only end in a false success
            shown = "; ".join(lost[:3]) + ("; ..." if len(lost) > 3 else "")
            raise ValueError(f"the scene starts with {len(lost)} lost object(s) after settling "
                             f"({shown}): place them on the table or shelf, within reach")
        self.clock = SimClock()

    def _police(self) -> None:
        """Park what left the workspace (each world knows its bodies)."""
        raise NotImplementedError

    def _lost_at_start(self) -> list[str]:
        """What is lost, or out of the robot's reach, once the scene settled (ground truth):
        one description each. :meth:`_settle` refuses a scene with any; a world that
        cannot lose objects keeps this default (none)."""
        return []

    # ------------------------------------------------------------------ stepping

    def _physics_step(self) -> None:
        p.stepSimulation(physicsClientId=self.client)
        self.clock.advance(PHYSICS_DT)

    def step(self, seconds: float) -> None:
        """Let the physics run for ``seconds`` with the robot holding its targets."""
        for _ in self.robot.wait(seconds):
            pass

    def idle(self, seconds: float) -> None:
        """A tree tick in which nothing moved (the runner calls this): physics runs on,
        so simulated time and the physics stay one clock."""
        self.step(seconds)

    # ------------------------------------------------------------------ ground truth helpers

    def _park_body(self, body: int, spot: Sequence[float]) -> None:
        """Freeze a lost body at ``spot``, far outside the scene."""
        p.resetBasePositionAndOrientation(body, spot, (0, 0, 0, 1), physicsClientId=self.client)
        p.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)
        p.changeDynamics(body, -1, mass=0.0, physicsClientId=self.client)

    def _teleport_body(self, body: int, pos: Sequence[float], yaw: float) -> None:
        """Put ``body`` at ``pos`` turned by ``yaw`` about the vertical, at rest."""
        p.resetBasePositionAndOrientation(body, list(pos), p.getQuaternionFromEuler([0, 0, yaw]),
                                          physicsClientId=self.client)
        p.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)

    # ------------------------------------------------------------------ World protocol

    def _sensed(self, frame: CameraFrame) -> CameraFrame:
        """What the sensor makes of a perfect render (its depth noise, if any)."""
        if self._noise is None or self._sensor_rng is None:
            return frame
        return noisy_frame(frame, self._sensor_rng, self._noise)

    def observe(self) -> CameraFrame:
        """Render the head camera (RGB-D) at the current simulated time, through the
        world's depth noise."""
        self._last_frame = self._sensed(self.camera.render(self.clock.now))
        return self._last_frame

    def observe_with_truth(self) -> tuple[CameraFrame, np.ndarray]:
        """An observation (noisy like :meth:`observe`) and the ground-truth body-id mask
        of the same render. The mask is for evaluation only."""
        frame, seg = self.camera.render_with_segmentation(self.clock.now)
        self._last_frame = self._sensed(frame)
        return self._last_frame, seg

    def _log_images(self, recorder: Any) -> CameraFrame:
        """The last observation's RGB and metric depth images (rendered if none yet);
        pixels without a measurement are logged as 0 (rerun's "no depth")."""
        frame = self._last_frame or self.observe()
        recorder.image("world/camera/rgb", frame.rgb)
        d = frame.depth_buffer.astype(np.float64)
        depth = frame.far * frame.near / (frame.far - (frame.far - frame.near) * d)
        recorder.depth("world/camera/depth", np.nan_to_num(depth, nan=0.0).astype(np.float32),
                       meter=1.0)
        return frame

    def truth_render(self) -> tuple[CameraFrame, np.ndarray]:
        """The camera's perfect frame (no sensor noise) and its body-id mask. Evaluation
        only."""
        return self.camera.render_with_segmentation(self.clock.now)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        robot = getattr(self, "robot", None)  # absent when building failed early
        if robot is not None:
            robot.close()
        with contextlib.suppress(p.error):
            p.disconnect(physicsClientId=self.client)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
