"""Realistic sensing and motion for the simulator: every parameter in one documented config.

:class:`NoiseConfig` groups three models (docs/noise.md gives the sources):

:class:`ActuationModel`
    What the base really does for a command. Magnitudes from habitat-sim's PyRobot LoCoBot
    noise model (``pyrobot_noisy_controls.py``, controller ``Proportional``) at
    ``noise_multiplier`` 0.5: a forward step overshoots by N(0.0085 m, 0.0035 m) and drifts
    sideways by N(0.021 m, 0.0115 m) with a heading change of N(0.0155 rad, 0.013 rad); a
    turn is off by N(0.0215 rad, 0.0085 rad) with a N(0.0015 m, 0.0015 m) shift. habitat
    always pushes to one side; here the side of the lateral and heading terms is drawn per
    action (a robot does not drift the same way forever).
:class:`OdometryModel`
    What the robot believes it did: the true motion plus zero-mean Gaussian error
    proportional to the motion (``translation_std_fraction`` of the distance travelled,
    ``yaw_std_rad_per_rad`` of the turn, ``yaw_std_rad_per_m`` per metre), integrated into a
    believed pose that drifts away from the truth. Observations carry the believed pose
    (the map is built from it); metrics use the true pose.
:class:`DepthModel`
    Axial noise ``sigma(z) = a + b (z - z0)^2`` (Nguyen, Izadi and Lovell 2012, Kinect:
    a = 0.0012 m, b = 0.0019 m⁻¹, z0 = 0.4 m), disparity quantisation with step
    ``c z^2`` (c = 1 / (f b · 8) for a 580 px focal length, 7.5 cm baseline and 1/8 sub-pixel
    disparity), at least ``quantum_m`` (1 mm); missing depth at depth discontinuities
    (``edge_dropout``), on specular or dark surfaces (``dark_surface_types``, whole surfaces
    missing with ``dark_surface_dropout``) and as random speckle (``speckle_dropout``).

``NOISE_CONFIGS["ideal"]`` switches every model off; ``NOISE_CONFIGS["realistic"]`` is the
default of ``strive eval``. :func:`noise_sha256` hashes the realistic parameters together with
the detector model (:mod:`strive.sim.detector`); a change of any parameter changes the hash
and needs a reason in docs/noise.md.

>>> cfg = NOISE_CONFIGS["realistic"]
>>> round(cfg.depth.sigma_m(4.0), 4)
0.0258
>>> NOISE_CONFIGS["ideal"].enabled
False
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Literal, get_args

import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from strive.core._model import FrozenModel
from strive.core.checks import check_option

__all__ = [
    "NOISE_CONFIGS",
    "NOISE_LEVELS",
    "ActuationModel",
    "DepthModel",
    "NoiseConfig",
    "NoiseLevel",
    "OdometryModel",
    "apply_depth_noise",
    "noise_config",
    "noise_sha256",
]


class ActuationModel(FrozenModel):
    """Gaussian actuation error per action (means are magnitudes; see the module notes)."""

    forward_mean_m: float = 0.0085
    forward_std_m: float = Field(default=0.0035, ge=0.0)
    lateral_mean_m: float = 0.021
    lateral_std_m: float = Field(default=0.0115, ge=0.0)
    forward_yaw_mean_rad: float = 0.0155
    forward_yaw_std_rad: float = Field(default=0.013, ge=0.0)
    turn_mean_rad: float = 0.0215
    turn_std_rad: float = Field(default=0.0085, ge=0.0)
    turn_shift_mean_m: float = 0.0015
    turn_shift_std_m: float = Field(default=0.0015, ge=0.0)

    def forward(self, step_m: float, rng: np.random.Generator) -> tuple[float, float, float]:
        """``(distance, lateral, heading change)`` of one commanded forward step.

        The distance never drops below 5 % of the command (habitat truncates the same way).
        """
        dist = step_m + float(rng.normal(self.forward_mean_m, self.forward_std_m))
        dist = max(0.05 * step_m, dist)
        side = 1.0 if rng.random() < 0.5 else -1.0
        lateral = side * float(rng.normal(self.lateral_mean_m, self.lateral_std_m))
        side = 1.0 if rng.random() < 0.5 else -1.0
        dyaw = side * float(rng.normal(self.forward_yaw_mean_rad, self.forward_yaw_std_rad))
        return dist, lateral, dyaw

    def turn(self, angle_rad: float, rng: np.random.Generator) -> tuple[float, float, float]:
        """``(forward shift, lateral shift, heading change)`` of one commanded turn.

        The turn over-rotates by the noise term (sign of the command), at least 5 % of the
        command is always turned.
        """
        sign = 1.0 if angle_rad >= 0 else -1.0
        extra = float(rng.normal(self.turn_mean_rad, self.turn_std_rad))
        dyaw = sign * max(0.05 * abs(angle_rad), abs(angle_rad) + extra)
        shift = float(rng.normal(self.turn_shift_mean_m, self.turn_shift_std_m))
        ang = float(rng.uniform(-math.pi, math.pi))
        return shift * math.cos(ang), shift * math.sin(ang), dyaw


class OdometryModel(FrozenModel):
    """Zero-mean odometry error proportional to the true motion of each action."""

    translation_std_fraction: float = Field(default=0.02, ge=0.0)
    yaw_std_rad_per_rad: float = Field(default=0.01, ge=0.0)
    yaw_std_rad_per_m: float = Field(default=0.005, ge=0.0)

    def measure(
        self, dx_m: float, dy_m: float, dyaw_rad: float, rng: np.random.Generator
    ) -> tuple[float, float, float]:
        """The measured ``(dx, dy, dyaw)`` (robot frame) of a true motion."""
        dist = math.hypot(dx_m, dy_m)
        sd_t = self.translation_std_fraction * dist
        mx = dx_m + float(rng.normal(0.0, sd_t)) if sd_t > 0 else dx_m
        my = dy_m + float(rng.normal(0.0, sd_t)) if sd_t > 0 else dy_m
        sd_r = self.yaw_std_rad_per_rad * abs(dyaw_rad) + self.yaw_std_rad_per_m * dist
        myaw = dyaw_rad + float(rng.normal(0.0, sd_r)) if sd_r > 0 else dyaw_rad
        return mx, my, myaw


class DepthModel(FrozenModel):
    """Depth sensor error model (see the module notes)."""

    sigma_a_m: float = Field(default=0.0012, ge=0.0)
    sigma_b_per_m: float = Field(default=0.0019, ge=0.0)
    sigma_z0_m: float = 0.4
    quantisation_per_m: float = Field(default=1.0 / (580.0 * 0.075 * 8.0), ge=0.0)
    quantum_m: float = Field(default=0.001, ge=0.0)
    edge_jump_m: float = Field(default=0.15, gt=0.0)
    edge_dropout: float = Field(default=0.5, ge=0.0, le=1.0)
    speckle_dropout: float = Field(default=0.01, ge=0.0, le=1.0)
    dark_surface_types: tuple[str, ...] = ("Television", "Mirror", "Laptop", "Window")
    dark_surface_dropout: float = Field(default=0.6, ge=0.0, le=1.0)

    def sigma_m(self, z_m: float) -> float:
        """Axial standard deviation at depth ``z_m``."""
        return self.sigma_a_m + self.sigma_b_per_m * (z_m - self.sigma_z0_m) ** 2


class NoiseConfig(FrozenModel):
    """Actuation, odometry and depth models; ``None`` switches a model off."""

    actuation: ActuationModel | None = ActuationModel()
    odometry: OdometryModel | None = OdometryModel()
    depth: DepthModel | None = DepthModel()

    @property
    def enabled(self) -> bool:
        """Whether any model is on."""
        return any(m is not None for m in (self.actuation, self.odometry, self.depth))


NoiseLevel = Literal["ideal", "realistic"]
"""A key of :data:`NOISE_CONFIGS`: every noise model off, or the measured defaults."""
NOISE_LEVELS: tuple[NoiseLevel, ...] = get_args(NoiseLevel)


NOISE_CONFIGS: dict[NoiseLevel, NoiseConfig] = {
    "ideal": NoiseConfig(actuation=None, odometry=None, depth=None),
    "realistic": NoiseConfig(),
}


def noise_config(level: NoiseLevel) -> NoiseConfig:
    """The config of ``level`` (``"ideal"`` or ``"realistic"``)."""
    return NOISE_CONFIGS[check_option(level, "noise", NOISE_LEVELS)]


def noise_sha256() -> str:
    """SHA-256 of the realistic noise parameters and the detector model file (hex)."""
    from strive.sim.detector import detector_model_bytes

    doc = json.dumps(NOISE_CONFIGS["realistic"].model_dump(mode="json"), sort_keys=True)
    h = hashlib.sha256(doc.encode())
    h.update(detector_model_bytes())
    return h.hexdigest()


def apply_depth_noise(
    depth: NDArray[np.float32],
    instance_ids: NDArray[np.int32] | None,
    *,
    model: DepthModel,
    dark_ids: frozenset[int] = frozenset(),
    rng: np.random.Generator,
) -> NDArray[np.float32]:
    """A noisy copy of ``depth`` (0 stays 0 = missing); the input is not modified.

    Parameters
    ----------
    depth : ndarray of float32, shape (H, W)
        Metres along the optical axis, 0 where invalid.
    instance_ids : ndarray of int32, shape (H, W), optional
        Rendered instance ids; pixels of ``dark_ids`` lose depth with
        ``model.dark_surface_dropout`` per surface and frame.
    model : DepthModel
    dark_ids : frozenset of int
        Instance ids of dark or specular surfaces.
    rng : numpy.random.Generator

    Returns
    -------
    ndarray of float32, shape (H, W)
    """
    import cv2  # its masked copies, absolute differences and scalar maxima are 3-8x numpy's

    d = np.ascontiguousarray(depth, dtype=np.float32)
    # axial noise: out = d + N(0, 1) · (a + b (d − z0)²), with few full-frame temporaries
    sigma = d - np.float32(model.sigma_z0_m)
    np.square(sigma, out=sigma)
    sigma *= np.float32(model.sigma_b_per_m)
    sigma += np.float32(model.sigma_a_m)
    out = rng.standard_normal(d.shape, dtype=np.float32)
    out *= sigma
    out += d
    if model.quantisation_per_m > 0 or model.quantum_m > 0:
        # step = max(quantum, c · d²); out = rint(out / step) · step
        step = np.square(d)
        step *= np.float32(model.quantisation_per_m)
        # the float32 value of each bound, as a double for OpenCV (same result as np.maximum)
        step = cv2.max(step, float(np.float32(model.quantum_m)), dst=step)
        if model.quantum_m < 1e-6:  # else the quantum already keeps the step >= 1e-6
            step = cv2.max(step, float(np.float32(1e-6)), dst=step)
        out /= step
        np.rint(out, out=out)
        out *= step
    drop = d <= 0
    drop |= out <= 0
    # one uniform draw per pixel serves both dropouts: [0, speckle) and [1 − edge, 1)
    u = rng.random(d.shape, dtype=np.float32)
    if model.speckle_dropout > 0:
        drop |= u < np.float32(model.speckle_dropout)
    if model.edge_dropout > 0:
        jump = np.zeros(d.shape, dtype=bool)
        dv = cv2.absdiff(d[1:], d[:-1]) > model.edge_jump_m
        dh = cv2.absdiff(d[:, 1:], d[:, :-1]) > model.edge_jump_m
        jump[1:, :] |= dv
        jump[:-1, :] |= dv
        jump[:, 1:] |= dh
        jump[:, :-1] |= dh
        jump &= u >= np.float32(1.0 - model.edge_dropout)
        drop |= jump
    if instance_ids is not None and dark_ids and model.dark_surface_dropout > 0:
        for k in sorted(dark_ids):
            if rng.random() < model.dark_surface_dropout:
                drop |= instance_ids == k
    cv2.copyTo(np.zeros_like(out), drop.view(np.uint8), out)  # out[drop] = 0, in place
    return out
