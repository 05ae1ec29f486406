"""A simulated robot: renders observations, executes discrete actions, keeps ground truth apart.

The agent is a disc of ``agent_radius_m`` moving on the ground-truth traversable grid
(:func:`strive.sim.world.ground_truth_map`). ``move_forward`` moves ``forward_step_m`` along the
heading; if the straight segment leaves the traversable grid the agent stops at the last free
point on it (checked every quarter cell), never sliding sideways, and the step counts as a
collision. Turns change the heading by ``turn_step_rad``. With :class:`ActuationNoise` every
action is perturbed by seeded Gaussian noise.

With ``noise=`` a :class:`strive.sim.noise.NoiseConfig` (needs ``rng``): its actuation model
perturbs every action, its odometry model integrates a *believed* pose from the measured motion
(observations carry the believed camera pose, so the policy's map drifts; :attr:`truth` stays
the real pose for metrics), and its depth model corrupts the rendered depth after rendering.
Without noise the believed pose is the true pose and nothing changes.

What the policy may use is :meth:`SimRobot.observe` (a :class:`SimObservation`, whose
``instance_ids`` only the simulated detector reads) and :meth:`SimRobot.act`.
:attr:`SimRobot.truth`, :attr:`SimRobot.house` and :attr:`SimRobot.ground_truth` are privileged,
for metrics only.

>>> from strive.sim.procedural import generate_house
>>> from strive.sim.world import ground_truth_map
>>> house = generate_house(n_rooms=3, rng=np.random.default_rng(1))
>>> robot = SimRobot(house, start_xy=(1.0, 1.0), start_yaw_rad=0.0)
>>> obs = robot.observe()
>>> obs.rgb.shape, obs.instance_ids.shape, obs.camera2world.position[2]
((480, 640, 3), (480, 640), 0.88)
>>> robot.act("turn_left"); round(robot.truth.yaw_rad, 4)
0.5236
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from strive.core.camera import CameraIntrinsics
from strive.core.checks import (
    check_array,
    check_finite_float,
    check_instance,
    check_option,
    check_positive,
)
from strive.core.defaults import CAMERA_HEIGHT_M
from strive.core.errors import InputError, InputTypeError
from strive.core.observation import Observation
from strive.core.pose import Pose3D
from strive.protocols import ACTIONS, Action
from strive.sim.house import House
from strive.sim.noise import NoiseConfig, apply_depth_noise
from strive.sim.render import Renderer
from strive.sim.world import GroundTruthMap, ground_truth_map

if TYPE_CHECKING:
    from strive.sim.episodes import Episode

__all__ = ["ActuationNoise", "RobotTruth", "SimObservation", "SimRobot"]


@dataclass(frozen=True, eq=False)
class SimObservation(Observation):
    """An :class:`~strive.core.observation.Observation` with the rendered instance ids.

    Attributes
    ----------
    instance_ids : ndarray of int32, shape (H, W)
        0 for walls, floor and ceiling, else :attr:`SimObject.instance_id`. Only the simulated
        detector reads it.
    """

    instance_ids: NDArray[np.int32] = field(kw_only=True)

    def __post_init__(self) -> None:
        super().__post_init__()
        ids = check_array(self.instance_ids, "instance_ids", ndim=2)
        if ids.shape != self.shape:
            raise InputError(
                f"instance_ids must have shape {self.shape} to match intrinsics; got {ids.shape}"
            )
        object.__setattr__(self, "instance_ids", ids.astype(np.int32, copy=False))


@dataclass(frozen=True)
class ActuationNoise:
    """Gaussian actuation noise per action.

    Attributes
    ----------
    forward_std_m : float
        Standard deviation of the distance of a forward step.
    lateral_std_m : float
        Standard deviation of the sideways drift of a forward step.
    turn_std_rad : float
        Standard deviation of the heading change of every action (turns and forward steps).
    """

    forward_std_m: float = 0.02
    lateral_std_m: float = 0.01
    turn_std_rad: float = math.radians(1.5)


@dataclass(frozen=True)
class RobotTruth:
    """Ground truth of the simulated agent (for metrics only)."""

    x: float
    """True position, world metres."""
    y: float
    """True position, world metres."""
    yaw_rad: float
    """True heading, counter-clockwise from +x, wrapped to ``[-pi, pi]``."""
    path_length_m: float = 0.0
    """Distance actually travelled."""
    collisions: int = 0
    """Forward steps that ended at an obstacle (a turn's small shift under noise never counts)."""
    steps: int = 0
    """Actions taken (``stop`` included; none after it)."""
    stopped: bool = False
    """Whether ``stop`` was called."""


class SimRobot:
    """A :class:`~strive.protocols.Robot` in a :class:`~strive.sim.house.House`.

    Parameters
    ----------
    house : House
    start_xy : (x, y)
        Start position in metres; must be traversable.
    start_yaw_rad : float
        Start heading.
    intrinsics : CameraIntrinsics, optional
        Defaults to 640×480, HFOV 79°.
    camera_height_m, forward_step_m, turn_step_rad, agent_radius_m : float
        Camera height (default :data:`strive.core.defaults.CAMERA_HEIGHT_M`), step length, turn
        angle and agent radius.
    actuation_noise : ActuationNoise, optional
        Perturb actions (needs ``rng``).
    rng : numpy.random.Generator, optional
        Source of the actuation noise.
    gt_map : GroundTruthMap, optional
        A precomputed ground-truth map for ``house`` with this agent radius.
    renderer : Renderer, optional
        A precomputed renderer for ``house`` (shared between episodes of a house).
    noise : NoiseConfig, optional
        Actuation, odometry and depth models (:mod:`strive.sim.noise`; needs ``rng``).
    """

    def __init__(
        self,
        house: House,
        *,
        start_xy: tuple[float, float],
        start_yaw_rad: float,
        intrinsics: CameraIntrinsics | None = None,
        camera_height_m: float = CAMERA_HEIGHT_M,
        forward_step_m: float = 0.25,
        turn_step_rad: float = math.radians(30.0),
        agent_radius_m: float = 0.18,
        actuation_noise: ActuationNoise | None = None,
        rng: np.random.Generator | None = None,
        gt_map: GroundTruthMap | None = None,
        renderer: Renderer | None = None,
        noise: NoiseConfig | None = None,
    ) -> None:
        check_instance(house, "house", House)
        self._house = house
        self.camera_height_m = check_positive(camera_height_m, "camera_height_m")
        self.forward_step_m = check_positive(forward_step_m, "forward_step_m")
        self.turn_step_rad = check_positive(turn_step_rad, "turn_step_rad")
        radius = check_positive(agent_radius_m, "agent_radius_m", allow_zero=True)
        if actuation_noise is not None and rng is None:
            raise InputError("actuation_noise needs an rng: pass rng=np.random.default_rng(seed)")
        if noise is not None and rng is None:
            raise InputError("noise needs an rng: pass rng=np.random.default_rng(seed)")
        if noise is not None and not isinstance(noise, NoiseConfig):
            raise InputTypeError(f"noise must be a NoiseConfig; got {type(noise).__name__}")
        self._noise = actuation_noise
        self._model = noise if noise is not None and noise.enabled else None
        self._rng = rng
        if gt_map is not None and abs(gt_map.agent_radius_m - radius) > 1e-9:
            raise InputError(
                f"gt_map was built for agent_radius_m={gt_map.agent_radius_m}; got {radius}"
            )
        self._gt = gt_map if gt_map is not None else ground_truth_map(house, agent_radius_m=radius)
        self._renderer = (
            renderer if renderer is not None else Renderer(house, intrinsics=intrinsics)
        )
        if intrinsics is not None and self._renderer.intrinsics != intrinsics:
            raise InputError("renderer intrinsics differ from intrinsics")
        xy = check_array(start_xy, "start_xy", shape=(2,), dtype=np.float64, finite=True)
        if not self._gt.is_traversable(xy):
            raise InputError(
                f"start_xy {tuple(float(v) for v in xy)} is not traversable in house "
                f"{house.house_id!r}"
            )
        yaw = _wrap(check_finite_float(start_yaw_rad, "start_yaw_rad"))
        self._truth = RobotTruth(x=float(xy[0]), y=float(xy[1]), yaw_rad=yaw)
        self._bx, self._by, self._byaw = self._truth.x, self._truth.y, yaw
        dark = self._model.depth.dark_surface_types if self._model and self._model.depth else ()
        self._dark_ids = frozenset(o.instance_id for o in house.objects if o.object_type in dark)

    @classmethod
    def from_episode(cls, house: House, episode: Episode, **kwargs: Any) -> SimRobot:
        """A robot at ``episode``'s start (habitat frame converted to the world frame).

        ``kwargs`` are passed on (``gt_map``, ``renderer``, ``actuation_noise``, ``rng`` ...).
        """
        x, y, yaw = episode.start_xy_yaw
        return cls(house, start_xy=(x, y), start_yaw_rad=yaw, **kwargs)

    # privileged -------------------------------------------------------------------------
    @property
    def house(self) -> House:
        """The house (ground truth; for metrics only)."""
        return self._house

    @property
    def ground_truth(self) -> GroundTruthMap:
        """The ground-truth map the robot moves on (for metrics only)."""
        return self._gt

    @property
    def truth(self) -> RobotTruth:
        """Pose, path length, collisions, steps and stop flag (for metrics only)."""
        return self._truth

    @property
    def intrinsics(self) -> CameraIntrinsics:
        """The camera model of the observations."""
        return self._renderer.intrinsics

    @property
    def believed_xy_yaw(self) -> tuple[float, float, float]:
        """The pose the robot believes it has (odometry); the true pose without noise."""
        if self._model is None:
            t = self._truth
            return (t.x, t.y, t.yaw_rad)
        return (self._bx, self._by, self._byaw)

    # Robot protocol ---------------------------------------------------------------------
    def camera_pose(self) -> Pose3D:
        """The optical-frame ``camera2world`` pose of the current (true) state."""
        t = self._truth
        return Pose3D.camera_from_base(t.x, t.y, t.yaw_rad, height_m=self.camera_height_m)

    def observe(self) -> SimObservation:
        """Render the current view (with noise: noisy depth, believed camera pose)."""
        pose = self.camera_pose()
        frame = self._renderer.render(pose)
        depth = frame.depth
        believed = pose
        model = self._model
        if model is not None and self._rng is not None:
            if model.depth is not None:
                depth = apply_depth_noise(
                    frame.depth,
                    frame.instance_ids,
                    model=model.depth,
                    dark_ids=self._dark_ids,
                    rng=self._rng,
                )
            believed = Pose3D.camera_from_base(
                self._bx, self._by, self._byaw, height_m=self.camera_height_m
            )
        return SimObservation(
            rgb=frame.rgb,
            depth=depth,
            camera2world=believed,
            intrinsics=self._renderer.intrinsics,
            step=self._truth.steps,
            instance_ids=frame.instance_ids,
        )

    def act(self, action: Action) -> None:
        """Execute ``action`` (one of :data:`strive.protocols.ACTIONS`).

        After ``stop`` the episode is over: later actions are ignored (and not counted).
        """
        check_option(action, "action", ACTIONS)
        if self._truth.stopped:
            return
        self._truth = replace(self._truth, steps=self._truth.steps + 1)
        noise = self._noise
        rng = self._rng
        if action == "stop":
            self._truth = replace(self._truth, stopped=True)
            return
        if self._model is not None and rng is not None:
            self._act_modelled(action, self._model, rng)
            return
        if action in ("turn_left", "turn_right"):
            sign = 1.0 if action == "turn_left" else -1.0
            d = sign * self.turn_step_rad
            if noise is not None and rng is not None:
                d += float(rng.normal(0.0, noise.turn_std_rad))
            self._turn_to(self._truth.yaw_rad + d)
            return
        dist, lateral, dyaw = self.forward_step_m, 0.0, 0.0
        if noise is not None and rng is not None:
            dist = max(0.0, dist + float(rng.normal(0.0, noise.forward_std_m)))
            lateral = float(rng.normal(0.0, noise.lateral_std_m))
            dyaw = float(rng.normal(0.0, noise.turn_std_rad))
        c, s = math.cos(self._truth.yaw_rad), math.sin(self._truth.yaw_rad)
        self._move(dist * c - lateral * s, dist * s + lateral * c)
        self._turn_to(self._truth.yaw_rad + dyaw)

    def _turn_to(self, yaw_rad: float) -> None:
        """Set the true heading (wrapped)."""
        self._truth = replace(self._truth, yaw_rad=_wrap(yaw_rad))

    def _move(self, dx: float, dy: float, *, collision: bool = True) -> float:
        """Move the true pose by world ``(dx, dy)`` up to the first blocked point; the fraction.

        A blocked move counts as a collision when ``collision`` (not for the small shift of
        a turn)."""
        length = math.hypot(dx, dy)
        if length <= 0:
            return 1.0
        step = self._gt.spec.resolution_m / 4.0
        k = max(1, math.ceil(length / step))
        t = np.linspace(0.0, 1.0, k + 1)[1:]
        now = self._truth
        pts = np.stack([now.x + t * dx, now.y + t * dy], axis=1)
        ok = self._gt.traversable_xy(pts)
        hit = not ok.all()
        if hit:
            first_bad = int(np.argmin(ok))
            frac = float(t[first_bad - 1]) if first_bad > 0 else 0.0
        else:
            frac = 1.0
        self._truth = replace(
            now,
            x=now.x + frac * dx,
            y=now.y + frac * dy,
            path_length_m=now.path_length_m + frac * length,
            collisions=now.collisions + int(hit and collision),
        )
        return frac

    def _act_modelled(self, action: Action, model: NoiseConfig, rng: np.random.Generator) -> None:
        """One action under the :class:`NoiseConfig` models; updates truth and belief."""
        start = self._truth
        x0, y0, yaw0 = start.x, start.y, start.yaw_rad
        turning = action in ("turn_left", "turn_right")
        if turning:
            angle = self.turn_step_rad if action == "turn_left" else -self.turn_step_rad
            fwd, lat, dyaw = (
                model.actuation.turn(angle, rng) if model.actuation else (0.0, 0.0, angle)
            )
        else:
            fwd, lat, dyaw = (
                model.actuation.forward(self.forward_step_m, rng)
                if model.actuation
                else (self.forward_step_m, 0.0, 0.0)
            )
        c, s = math.cos(yaw0), math.sin(yaw0)
        self._move(fwd * c - lat * s, fwd * s + lat * c, collision=not turning)
        self._turn_to(yaw0 + dyaw)
        # true motion in the robot frame at the start of the action
        wx, wy = self._truth.x - x0, self._truth.y - y0
        rx, ry = wx * c + wy * s, -wx * s + wy * c
        ryaw = _wrap(self._truth.yaw_rad - yaw0)
        if model.odometry is not None:
            rx, ry, ryaw = model.odometry.measure(rx, ry, ryaw, rng)
        bc, bs = math.cos(self._byaw), math.sin(self._byaw)
        self._bx += rx * bc - ry * bs
        self._by += rx * bs + ry * bc
        self._byaw = _wrap(self._byaw + ryaw)


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))
