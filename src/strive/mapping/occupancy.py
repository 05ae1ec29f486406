"""The incremental 2.5-D map: posed depth frames in, occupancy/explored/wall grids out.

>>> import math
>>> from strive.core import CameraIntrinsics, Observation, Pose3D
>>> cam = CameraIntrinsics.from_hfov(width=64, height=48)
>>> depth = np.full((48, 64), 2.975, dtype=np.float32)     # a wall 2.975 m ahead
>>> obs = Observation(rgb=np.zeros((48, 64, 3), np.uint8), depth=depth,
...                   camera2world=Pose3D.camera_from_base(0.0, 0.0, 0.0), intrinsics=cam)
>>> m = OccupancyMap(MapConfig(pixel_stride=1))   # every pixel of this tiny frame
>>> update = m.integrate(obs)
>>> from strive.geometry import world_to_cell
>>> r, c = world_to_cell([[1.5, 0.0]], m.spec)[0]
>>> bool(m.free[r, c]), bool(m.traversable[r, c])
(True, True)
>>> r, c = world_to_cell([[2.975, 0.0]], m.spec)[0]
>>> bool(m.obstacle[r, c]), float(m.wall_evidence[r, c]) > 0.5
(True, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from strive.core.camera import CameraIntrinsics
from strive.core.checks import check_instance, check_positive
from strive.core.errors import InputTypeError
from strive.core.grid import GridSpec
from strive.core.observation import Observation
from strive.geometry.camera import camera_rays, pixel_rays, split_heading
from strive.mapping.config import MapConfig
from strive.mapping.frontiers import FrontierCluster, frontier_clusters, frontier_mask

__all__ = ["MapUpdate", "OccupancyMap"]

_POPCOUNT8 = np.array([bin(i).count("1") for i in range(256)], dtype=np.uint8)


@dataclass(frozen=True)
class MapUpdate:
    """What one :meth:`OccupancyMap.integrate` call did.

    Attributes
    ----------
    n_points : int
        Valid depth points integrated.
    grew : bool
        The grid was enlarged (its origin may have moved by whole cells).
    shift_cells : (int, int)
        How far old cell indices moved: ``new = old + shift`` (rows, cols).
    window : (r0, r1, c0, c1)
        Cell window touched by the frame (half-open), in the new grid.
    """

    n_points: int
    grew: bool
    shift_cells: tuple[int, int]
    window: tuple[int, int, int, int]


class _TiltRays:
    """Per-pixel ray geometry of one camera tilt, shared by every heading.

    A frame's rotation splits into a heading about the world z axis and a tilt
    (:func:`strive.geometry.split_heading`). Everything here depends on the tilt only, so it is
    computed once in float64 (stored as float32) and reused while the robot turns and drives;
    per frame the map only rotates the horizontal direction by the heading.

    Attributes
    ----------
    qx, qy, qz : ndarray of float32, shape (P,)
        World direction of each pixel's optical ray ``(x, y, 1)`` in the heading frame
        (x along the heading, z up): a pixel's point is ``camera + depth · R_z(heading) q``.
    horizontal : ndarray of float32, shape (P,)
        ``hypot(qx, qy)``: horizontal range per metre of depth.
    azimuth_bins : ndarray of float32, shape (P,)
        ``(atan2(qy, qx) + π) / bin_w``: azimuth relative to the heading, in carving bins.
    columns : bool
        Every image column has one azimuth and one horizontal factor (a level camera, no
        roll or pitch): free space is then carved from per-column extremes.
    """

    def __init__(
        self,
        intrinsics: CameraIntrinsics,
        stride: int,
        tilt: NDArray[np.float64],
        bin_w: float,
    ) -> None:
        rays = camera_rays(intrinsics, stride=stride)  # (3, P) float64
        q = tilt @ rays
        horizontal = np.hypot(q[0], q[1])
        azimuth = np.arctan2(q[1], q[0])
        self.qx = q[0].astype(np.float32)
        self.qy = q[1].astype(np.float32)
        self.qz = q[2].astype(np.float32)
        w = len(pixel_rays(intrinsics, stride=stride)[0])
        grid_az = azimuth.reshape(-1, w)
        grid_h = horizontal.reshape(-1, w)
        # a level camera: the azimuth and horizontal factor of a pixel depend on its column only
        # (up to float64 rounding, far below the float32 the points are computed in)
        self.columns = bool(
            np.all(np.abs(grid_az - grid_az[0]) < 1e-9)
            and np.all(np.abs(grid_h - grid_h[0]) < 1e-9)
        )
        self.horizontal = horizontal.astype(np.float32)
        self.azimuth_bins = ((azimuth + math.pi) / bin_w).astype(np.float32)
        self.column_horizontal = grid_h[0].astype(np.float32)
        self.column_azimuth_bins = ((grid_az[0] + math.pi) / bin_w).astype(np.float32)


class _RayCache:
    """The :class:`_TiltRays` of the last (intrinsics, stride, tilt) seen."""

    def __init__(self) -> None:
        self.key: tuple[Any, ...] | None = None
        self.rays: _TiltRays | None = None

    def get(
        self, intrinsics: CameraIntrinsics, stride: int, tilt: NDArray[np.float64], bin_w: float
    ) -> _TiltRays:
        k = intrinsics
        # tilts equal to 1e-9 share the entry: the difference is far below float32 precision
        tilt_key = (np.round(tilt, 9) + 0.0).tobytes()
        key = (k.width, k.height, k.fx, k.fy, k.cx, k.cy, stride, bin_w, tilt_key)
        if key != self.key or self.rays is None:
            self.rays = _TiltRays(k, stride, tilt, bin_w)
            self.key = key
        return self.rays


class OccupancyMap:
    """Incremental 2.5-D map of one storey, integrating posed depth frames.

    The map keeps per-cell evidence — obstacle hits in the obstacle band, floor hits, free space
    carved along depth rays, a bitmask of occupied height bins in the wall slice and the highest
    point — and derives the grids the layers use. It grows (by whole cells, so old cells keep
    their content) when a frame reaches past its extent.

    Free space is carved per azimuth bin: along each horizontal direction the camera sees, the
    floor is free up to the nearest obstacle point in that direction (or to the farthest floor
    point when there is none). Obstacle evidence is never erased by carving.

    Parameters
    ----------
    config : MapConfig, optional
        Parameters; defaults from DESIGN.md §4.
    center_xy : (float, float)
        World position of the centre of the initial grid.
    initial_size_m : float
        Side of the initial square grid.
    grow_margin_m : float
        Extra room added on each side that must grow.
    """

    def __init__(
        self,
        config: MapConfig | None = None,
        *,
        center_xy: tuple[float, float] = (0.0, 0.0),
        initial_size_m: float = 10.0,
        grow_margin_m: float = 5.0,
    ) -> None:
        self.config = config if config is not None else MapConfig()
        if not isinstance(self.config, MapConfig):
            raise InputTypeError(f"config must be a MapConfig; got {type(config).__name__}")
        size = check_positive(initial_size_m, "initial_size_m")
        self._margin_m = check_positive(grow_margin_m, "grow_margin_m")
        res = self.config.resolution_m
        n = max(1, int(math.ceil(size / res)))
        x0 = math.floor((center_xy[0] - 0.5 * n * res) / res) * res
        y0 = math.floor((center_xy[1] - 0.5 * n * res) / res) * res
        self._spec = GridSpec(origin_xy=(x0, y0), resolution_m=res, shape=(n, n))
        self._obstacle_hits = np.zeros((n, n), np.uint16)
        self._floor_hits = np.zeros((n, n), np.uint16)
        self._carved = np.zeros((n, n), bool)
        self._wall_bits = np.zeros((n, n), np.uint32)
        self._height_max = np.full((n, n), np.nan, np.float32)
        self._rays = _RayCache()
        self._derived: dict[str, NDArray[Any]] = {}
        self._frames = 0
        self._disc = self._agent_disc()

    # ------------------------------------------------------------------ properties
    @property
    def spec(self) -> GridSpec:
        """The current grid geometry."""
        return self._spec

    @property
    def frames(self) -> int:
        """Number of frames integrated."""
        return self._frames

    def _ro(self, arr: NDArray[Any]) -> NDArray[Any]:
        view = arr.view()
        view.flags.writeable = False
        return view

    @property
    def obstacle(self) -> NDArray[np.bool_]:
        """Cells with at least ``min_obstacle_hits`` points in the obstacle band (read-only)."""
        if "obstacle" not in self._derived:
            self._derived["obstacle"] = self._obstacle_hits >= self.config.min_obstacle_hits
        return self._ro(self._derived["obstacle"])

    @property
    def observed(self) -> NDArray[np.bool_]:
        """Cells with any evidence: carved, floor or obstacle hits (read-only)."""
        if "observed" not in self._derived:
            self._derived["observed"] = (
                self._carved | (self._floor_hits > 0) | (self._obstacle_hits > 0)
            )
        return self._ro(self._derived["observed"])

    @property
    def free(self) -> NDArray[np.bool_]:
        """Known free floor: carved or floor hits, and not an obstacle (read-only)."""
        if "free" not in self._derived:
            self._derived["free"] = (self._carved | (self._floor_hits > 0)) & ~self.obstacle
        return self._ro(self._derived["free"])

    @property
    def traversable(self) -> NDArray[np.bool_]:
        """Free cells whose distance to every obstacle cell's edge is at least
        ``agent_radius_m`` (read-only)."""
        if "traversable" not in self._derived:
            import cv2

            free = self.free
            obstacle = self.obstacle
            if self.config.agent_radius_m > 0 and obstacle.any():
                src = (~obstacle).astype(np.uint8)
                dist = cv2.distanceTransform(src, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
                # the nearest obstacle cell's edge (half a cell nearer than its centre) must be
                # at least the agent radius away
                clear = (dist - 0.5) * self.config.resolution_m >= self.config.agent_radius_m
                self._derived["traversable"] = free & clear
            else:
                self._derived["traversable"] = free.copy()
        return self._ro(self._derived["traversable"])

    @property
    def frontier(self) -> NDArray[np.bool_]:
        """Traversable cells with an unobserved 8-neighbour (read-only)."""
        if "frontier" not in self._derived:
            self._derived["frontier"] = frontier_mask(self.traversable, self.observed)
        return self._ro(self._derived["frontier"])

    @property
    def wall_evidence(self) -> NDArray[np.float32]:
        """Share of wall-slice height bins holding points, in [0, 1] (read-only).

        Tall vertical surfaces approach 1, low furniture stays low, floor is 0. Counting bins
        rather than points makes it independent of how often a cell was seen.
        """
        if "wall_evidence" not in self._derived:
            b = self._wall_bits
            count = (
                _POPCOUNT8[b & 0xFF]
                + _POPCOUNT8[(b >> 8) & 0xFF]
                + _POPCOUNT8[(b >> 16) & 0xFF]
                + _POPCOUNT8[(b >> 24) & 0xFF]
            )
            self._derived["wall_evidence"] = (count / self.config.n_wall_bins).astype(np.float32)
        return self._ro(self._derived["wall_evidence"])

    @property
    def height_max_m(self) -> NDArray[np.float32]:
        """Highest point seen in each cell, metres; NaN where none (read-only)."""
        return self._ro(self._height_max)

    @property
    def obstacle_hits(self) -> NDArray[np.uint16]:
        """Raw obstacle-band point counts (read-only)."""
        return self._ro(self._obstacle_hits)

    def frontier_clusters(
        self,
        *,
        exclude_xy: tuple[float, float] | None = None,
        exclude_radius_m: float = 0.945,
        link_distance_m: float = 0.3,
        min_cells: int = 3,
    ) -> list[FrontierCluster]:
        """Frontier clusters of the current map (see :func:`strive.mapping.frontier_clusters`)."""
        return frontier_clusters(
            self.frontier,
            self._spec,
            exclude_xy=exclude_xy,
            exclude_radius_m=exclude_radius_m,
            link_distance_m=link_distance_m,
            min_cells=min_cells,
        )

    def nbytes(self) -> int:
        """Bytes held by the evidence grids."""
        return int(
            self._obstacle_hits.nbytes
            + self._floor_hits.nbytes
            + self._carved.nbytes
            + self._wall_bits.nbytes
            + self._height_max.nbytes
        )

    # ------------------------------------------------------------------ integration
    def integrate(self, observation: Observation) -> MapUpdate:
        """Fuse one posed depth frame into the map.

        Invalid depth (NaN, inf, 0, outside ``[depth_min_m, depth_max_m]``) is dropped before
        anything reaches the grids.

        Parameters
        ----------
        observation : Observation
            The frame; only ``depth``, ``camera2world`` and ``intrinsics`` are read.

        Returns
        -------
        MapUpdate
        """
        check_instance(observation, "observation", Observation)
        cfg = self.config
        pose = observation.camera2world
        stride = cfg.pixel_stride
        k = observation.intrinsics
        n_bins, bin_w = self._azimuth_bins(k)
        heading, tilt = split_heading(pose.rotation)
        geo = self._rays.get(k, stride, tilt, bin_w)
        t = pose.position
        depth = observation.depth
        d = (depth[::stride, ::stride] if stride > 1 else depth).reshape(-1)
        f32 = np.float32
        # height first: the floor cut joins the depth range in the validity mask
        with np.errstate(invalid="ignore"):
            pz = geo.qz * d  # inf · 0 is NaN, rejected below
            pz += f32(t[2])
            valid = d >= f32(cfg.depth_min_m)
            valid &= d <= f32(cfg.depth_max_m)
            valid &= pz >= f32(cfg.floor_min_z_m)
        n_points = int(np.count_nonzero(valid))
        if n_points < d.size:
            # invalid pixels stay in place (no compaction): their point moves to the camera and
            # their height becomes NaN, which every evidence test below rejects
            d = np.where(valid, d, f32(0.0))
            pz[~valid] = np.nan
        spec = self._spec
        res = spec.resolution_m
        x0, y0 = spec.origin_xy
        inv = 1.0 / res
        cam_xy = (float(t[0]), float(t[1]))
        # the points in cell units of the current grid: col = (x − x0) / res, row = (y − y0) / res
        ch, sh = f32(math.cos(heading) * inv), f32(math.sin(heading) * inv)
        hx = geo.qx * d
        hy = geo.qy * d
        colf = hx * ch
        colf -= hy * sh
        colf += f32((cam_xy[0] - x0) * inv)
        rowf = hx * sh
        rowf += hy * ch
        rowf += f32((cam_xy[1] - y0) * inv)
        del hx, hy
        cam_col, cam_row = (cam_xy[0] - x0) * inv, (cam_xy[1] - y0) * inv
        lo_c, hi_c = min(float(colf.min()), cam_col), max(float(colf.max()), cam_col)
        lo_r, hi_r = min(float(rowf.min()), cam_row), max(float(rowf.max()), cam_row)
        r = cfg.agent_radius_m + cfg.resolution_m
        shift, grew = self._ensure_contains(
            x0 + lo_c * res - r, y0 + lo_r * res - r, x0 + hi_c * res + r, y0 + hi_r * res + r
        )
        if grew:
            # the origin moved by whole cells
            colf += f32(shift[1])
            rowf += f32(shift[0])
            lo_c, hi_c, lo_r, hi_r = (
                lo_c + shift[1],
                hi_c + shift[1],
                lo_r + shift[0],
                hi_r + shift[0],
            )
        spec = self._spec
        x0, y0 = spec.origin_xy
        cam_r = int(math.floor((cam_xy[1] - y0) / res))
        cam_c = int(math.floor((cam_xy[0] - x0) / res))
        h, w = spec.shape
        # every point lies at least one cell inside the grid now, so truncation equals floor
        r0, r1 = max(int(math.floor(lo_r)) - 4, 0), min(int(math.floor(hi_r)) + 5, h)
        c0, c1 = max(int(math.floor(lo_c)) - 4, 0), min(int(math.floor(hi_c)) + 5, w)
        wh, ww = r1 - r0, c1 - c0
        n_local = wh * ww
        local = rowf.astype(np.int32)
        local *= np.int32(ww)
        local += colf.astype(np.int32)
        local -= np.int32(r0 * ww + c0)
        del colf, rowf

        # one counting pass: code 3·cell + (1 obstacle band | 2 floor | 0 other or invalid)
        with np.errstate(invalid="ignore"):
            kind = (pz <= f32(cfg.obstacle_max_z_m)).view(np.uint8)
            kind += (pz < f32(cfg.obstacle_min_z_m)).view(np.uint8)
        code = local * np.int32(3)
        code += kind
        counts = np.bincount(code, minlength=3 * n_local).reshape(wh, ww, 3)
        del code
        win = (slice(r0, r1), slice(c0, c1))
        oh = self._obstacle_hits[win].astype(np.int64) + counts[..., 1]
        self._obstacle_hits[win] = np.minimum(oh, np.iinfo(np.uint16).max)
        fh = self._floor_hits[win].astype(np.int64) + counts[..., 2]
        self._floor_hits[win] = np.minimum(fh, np.iinfo(np.uint16).max)

        # wall slice bitmask: presence of (cell, height bin) pairs, packed 32 bins per cell
        with np.errstate(invalid="ignore"):
            wall = pz >= f32(cfg.wall_min_z_m)
            wall &= pz < f32(cfg.wall_max_z_m)
        if wall.any():
            nb = cfg.n_wall_bins
            hb = pz[wall]
            hb -= f32(cfg.wall_min_z_m)
            hb *= f32(1.0 / cfg.wall_bin_m)
            bins = hb.astype(np.int32)
            np.minimum(bins, np.int32(nb - 1), out=bins)
            pair = local[wall]
            pair *= np.int32(32)
            pair += bins
            present = np.zeros(n_local * 32, dtype=bool)
            present[pair] = True
            packed = np.packbits(present.reshape(n_local, 32), axis=1, bitorder="little")
            self._wall_bits[win] |= packed.view("<u4").reshape(wh, ww).astype(np.uint32)

        # highest point per cell (fmax skips the NaN heights of invalid pixels)
        if n_points:
            hm = np.full(n_local, -np.inf, dtype=np.float32)
            (np.maximum if n_points == d.size else np.fmax).at(hm, local, pz)
            newmax = np.fmax(self._height_max[win], hm.reshape(wh, ww))
            newmax[np.isneginf(newmax)] = np.nan
            self._height_max[win] = newmax

        self._carve(d, kind, geo, heading, n_bins, bin_w, cam_xy, (r0, r1, c0, c1))
        self._mark_footprint(cam_r, cam_c)
        self._derived.clear()
        self._frames += 1
        return MapUpdate(n_points=n_points, grew=grew, shift_cells=shift, window=(r0, r1, c0, c1))

    def _azimuth_bins(self, intrinsics: CameraIntrinsics) -> tuple[int, float]:
        """Number and width of the carving azimuth bins (two sampled columns per bin)."""
        bin_w = intrinsics.hfov_rad / max(8, intrinsics.width // (2 * self.config.pixel_stride))
        return int(math.ceil(2 * math.pi / bin_w)), bin_w

    def _agent_disc(self) -> NDArray[np.bool_]:
        res = self.config.resolution_m
        k = int(math.ceil(self.config.agent_radius_m / res))
        yy, xx = np.mgrid[-k : k + 1, -k : k + 1]
        disc: NDArray[np.bool_] = np.hypot(yy, xx) * res <= self.config.agent_radius_m + 1e-9
        return disc

    def _mark_footprint(self, cam_r: int, cam_c: int) -> None:
        """The robot stands on its footprint: those cells are known free floor."""
        k = self._disc.shape[0] // 2
        h, w = self._spec.shape
        r0, r1 = cam_r - k, cam_r + k + 1
        c0, c1 = cam_c - k, cam_c + k + 1
        if r0 < 0 or c0 < 0 or r1 > h or c1 > w:
            return
        self._carved[r0:r1, c0:c1] |= self._disc

    def _carve(
        self,
        d: NDArray[np.float32],
        kind: NDArray[np.uint8],
        geo: _TiltRays,
        heading: float,
        n_bins: int,
        bin_w: float,
        cam_xy: tuple[float, float],
        window: tuple[int, int, int, int],
    ) -> None:
        """Mark free the floor cells between the camera and what it saw, per azimuth bin.

        ``kind`` is 1 for obstacle-band points, 2 for floor points and 0 for the rest; a point's
        horizontal range is its depth times ``geo.horizontal`` and its azimuth is its azimuth
        relative to the heading (cached per tilt) plus the heading.
        """
        if not kind.any():
            return
        f32 = np.float32
        # a point's bin: its world azimuth + π, in bins, wrapped to one turn (period bins; the
        # last bin of the turn is partial when period is not whole)
        period = 2 * math.pi / bin_w
        shift = (heading / bin_w) % period  # azimuth_bins + shift lies in [0, 2·period]
        if geo.columns:
            w = geo.column_horizontal.size
            d2 = d.reshape(-1, w)
            k2 = kind.reshape(-1, w)
            # farthest low point and nearest obstacle point of each image column
            far_col = (d2 * (k2 != 0)).max(axis=0)
            near_col = (d2 + (k2 != 1) * f32(1e30)).min(axis=0)
            near_col[near_col >= f32(1e29)] = np.inf
            far_col *= geo.column_horizontal
            near_col *= geo.column_horizontal
            t = geo.column_azimuth_bins + shift
            np.subtract(t, period, out=t, where=t >= period)
            bins = t.astype(np.intp) % n_bins
            far = np.zeros(n_bins, dtype=np.float32)
            np.maximum.at(far, bins, far_col)
            near = np.full(n_bins, np.inf, dtype=np.float32)
            np.minimum.at(near, bins, near_col)
        else:
            low = kind != 0
            rng = (d * geo.horizontal)[low]
            obs = kind[low] == 1
            t = geo.azimuth_bins[low]
            t += f32(shift)
            np.subtract(t, f32(period), out=t, where=t >= f32(period))
            bins = t.astype(np.intp)
            bins[bins >= n_bins] = 0  # exactly one turn
            far = np.zeros(n_bins, dtype=np.float32)
            np.maximum.at(far, bins, rng)
            near = np.full(n_bins, np.inf, dtype=np.float32)
            np.minimum.at(near, bins[obs], rng[obs])
        res = self._spec.resolution_m
        limit = np.minimum(far.astype(np.float64), near.astype(np.float64) - 0.5 * res)
        r0, r1, c0, c1 = window
        x0, y0 = self._spec.origin_xy
        cy = y0 + (np.arange(r0, r1) + 0.5) * res - cam_xy[1]
        cx = x0 + (np.arange(c0, c1) + 0.5) * res - cam_xy[0]
        gx, gy = np.meshgrid(cx, cy)
        cell_rng = np.hypot(gx, gy)
        cell_bin = ((np.arctan2(gy, gx) + math.pi) / bin_w).astype(np.int64) % n_bins
        carve = cell_rng <= limit[cell_bin]
        self._carved[r0:r1, c0:c1] |= carve

    def _ensure_contains(
        self, x_lo: float, y_lo: float, x_hi: float, y_hi: float
    ) -> tuple[tuple[int, int], bool]:
        spec = self._spec
        res = spec.resolution_m
        ex0, ey0, ex1, ey1 = spec.extent_xy
        if x_lo >= ex0 and y_lo >= ey0 and x_hi < ex1 and y_hi < ey1:
            return (0, 0), False
        m = self._margin_m
        add_left = int(math.ceil((ex0 - x_lo + m) / res)) if x_lo < ex0 else 0
        add_bottom = int(math.ceil((ey0 - y_lo + m) / res)) if y_lo < ey0 else 0
        add_right = int(math.ceil((x_hi - ex1 + m) / res)) if x_hi >= ex1 else 0
        add_top = int(math.ceil((y_hi - ey1 + m) / res)) if y_hi >= ey1 else 0
        pad = ((add_bottom, add_top), (add_left, add_right))
        self._obstacle_hits = np.pad(self._obstacle_hits, pad)
        self._floor_hits = np.pad(self._floor_hits, pad)
        self._carved = np.pad(self._carved, pad)
        self._wall_bits = np.pad(self._wall_bits, pad)
        self._height_max = np.pad(self._height_max, pad, constant_values=np.nan)
        h, w = self._obstacle_hits.shape
        self._spec = GridSpec(
            origin_xy=(spec.origin_xy[0] - add_left * res, spec.origin_xy[1] - add_bottom * res),
            resolution_m=res,
            shape=(h, w),
        )
        self._derived.clear()
        return (add_bottom, add_left), True
