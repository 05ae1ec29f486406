"""Occupancy map files: ROS ``map_server`` YAML + image, plain PNG/PGM, and label PNGs.

ROS ``map_server`` semantics (http://wiki.ros.org/map_server): the YAML names ``image``
(relative to the YAML file), ``resolution`` (m/px), ``origin`` ``[x, y, yaw]`` (world pose of
the lower-left pixel), ``negate``, ``occupied_thresh``, ``free_thresh`` and ``mode``
(``trinary`` default, ``scale``, ``raw``). For ``trinary`` and ``scale`` a pixel value ``v``
(channels averaged) gives ``p = (255 - v) / 255`` (``v / 255`` when ``negate``); ``p >
occupied_thresh`` is occupied, ``p < free_thresh`` is free, anything between is unknown (``scale``
would keep it as a partial probability; a room segmentation needs the three classes). For
``raw`` the value is the occupancy in percent (0–100), anything above 100 is unknown. A pixel
with alpha 0 is unknown. ``yaw`` is accepted and ignored, as most of ROS does (a warning is
logged when it is not zero).

A bare image (PNG/PGM) uses ``pixel >= 250`` = free and ``pixel <= 89`` (``p > 0.65``, the
ROS default) = occupied, anything between unknown, at ``resolution_m`` (default 0.05 m/px) with
the origin at ``(0, 0)``. ``free_thresh``, ``occupied_thresh`` and ``negate`` (the CLI's
``--free-thresh``, ``--occupied-thresh``, ``--negate``) replace these with the map_server rule
for images of another encoding. Grey pixels between the thresholds (anti-aliased wall edges)
are unknown, and the room segmentation treats unknown as a barrier that is never labelled, so
grey walls stay walls.

Image row 0 is the *top* of the map (largest y); strive grids have row 0 at the smallest y.
:func:`load_occupancy_map` flips on the way in and :func:`save_label_png` flips back, so a label
PNG lies pixel for pixel over its input image.

>>> text = "image: m.pgm\\nresolution: 0.05\\norigin: [-1.0, -2.5, 0.0]\\nnegate: 0\\n"
>>> cfg = parse_map_yaml(text, source="m.yaml")
>>> cfg.resolution_m, cfg.origin_xy, cfg.mode
(0.05, (-1.0, -2.5), 'trinary')
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from strive.core.checks import check_array, check_option, check_positive
from strive.core.errors import FileFormatError, InputError
from strive.core.grid import GridSpec

__all__ = [
    "DEFAULT_RESOLUTION_M",
    "IMAGE_FREE_MIN",
    "MapYaml",
    "OccupancyGrid",
    "classify_pixels",
    "load_occupancy_map",
    "parse_map_yaml",
    "render_overlay",
    "save_label_png",
    "save_overlay_png",
]

logger = logging.getLogger(__name__)

#: Resolution of a bare image map, metres per pixel.
DEFAULT_RESOLUTION_M = 0.05
#: A bare image's pixels at or above this value are free.
IMAGE_FREE_MIN = 250

MapMode = Literal["trinary", "scale", "raw"]
_MODES: tuple[MapMode, ...] = ("trinary", "scale", "raw")
_IMAGE_SUFFIXES = (".png", ".pgm", ".ppm", ".pnm", ".bmp", ".tif", ".tiff", ".jpg", ".jpeg")


@dataclass(frozen=True)
class MapYaml:
    """The fields of a ROS ``map_server`` YAML file (``image`` resolved against its folder)."""

    image: Path
    resolution_m: float
    origin_xy: tuple[float, float]
    origin_yaw_rad: float = 0.0
    negate: bool = False
    occupied_thresh: float = 0.65
    free_thresh: float = 0.196
    mode: MapMode = "trinary"


@dataclass(frozen=True)
class OccupancyGrid:
    """An occupancy map in strive orientation (row 0 at the smallest y).

    Attributes
    ----------
    occupied, free, unknown : ndarray of bool, shape spec.shape
        Disjoint; together they cover the grid.
    spec : GridSpec
        World geometry of the grid.
    source : Path or None
        The file it came from.
    """

    occupied: NDArray[np.bool_]
    free: NDArray[np.bool_]
    unknown: NDArray[np.bool_]
    spec: GridSpec
    source: Path | None = None


# --------------------------------------------------------------------------- YAML


def _scalar(text: str) -> Any:
    t = text.strip()
    if len(t) >= 2 and t[0] == t[-1] and t[0] in "\"'":
        return t[1:-1]
    low = t.lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    try:
        return int(t)
    except ValueError:
        pass
    try:
        return float(t)
    except ValueError:
        return t


def _simple_yaml(text: str, source: str) -> dict[str, Any]:
    """The flat ``key: value`` subset of YAML that map_server files use (flow lists allowed)."""
    out: dict[str, Any] = {}
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.split(" #", 1)[0].rstrip()
        if not line.strip() or line.lstrip().startswith("#") or line.strip() == "---":
            continue
        if line[0].isspace() or ":" not in line:
            raise FileFormatError(
                f"{source}: line {n} is not a flat 'key: value' entry (install strive[yaml] "
                f"for full YAML): {raw.strip()!r}"
            )
        key, value = line.split(":", 1)
        value = value.strip()
        if value.startswith("["):
            if not value.endswith("]"):
                raise FileFormatError(f"{source}: line {n}: unterminated list {value!r}")
            inner = value[1:-1].strip()
            out[key.strip()] = [_scalar(v) for v in inner.split(",")] if inner else []
        else:
            out[key.strip()] = _scalar(value)
    return out


def _load_yaml_text(text: str, source: str) -> dict[str, Any]:
    try:
        import yaml
    except ImportError:
        return _simple_yaml(text, source)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        msg = " ".join(str(exc).split())
        raise FileFormatError(f"{source}: not valid YAML: {msg}") from exc
    if not isinstance(data, dict):
        raise FileFormatError(f"{source}: expected a mapping of map_server keys")
    return data


def _num(data: dict[str, Any], key: str, source: str, default: float | None = None) -> float:
    if key not in data:
        if default is None:
            raise FileFormatError(f"{source}: missing required key {key!r}")
        return default
    v = data[key]
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise FileFormatError(f"{source}: {key} must be a number; got {v!r}")
    return float(v)


def parse_map_yaml(text: str, *, source: str | os.PathLike[str] = "<yaml>") -> MapYaml:
    """Parse the text of a map_server YAML file.

    Parameters
    ----------
    text : str
        The file contents.
    source : str or path
        The file name, used in errors and to resolve ``image``.

    Returns
    -------
    MapYaml
    """
    src = str(source)
    data = _load_yaml_text(text, src)
    if "image" not in data or not isinstance(data["image"], str) or not data["image"]:
        raise FileFormatError(f"{src}: missing required key 'image' (the map image file)")
    res = _num(data, "resolution", src)
    if not res > 0 or not np.isfinite(res):
        raise FileFormatError(f"{src}: resolution must be > 0; got {res}")
    origin = data.get("origin")
    if (
        not isinstance(origin, list)
        or len(origin) not in (2, 3)
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in origin)
    ):
        raise FileFormatError(f"{src}: origin must be a list [x, y, yaw]; got {origin!r}")
    negate_raw = data.get("negate", 0)
    if negate_raw not in (0, 1, True, False):
        raise FileFormatError(f"{src}: negate must be 0 or 1; got {negate_raw!r}")
    occ = _num(data, "occupied_thresh", src, 0.65)
    free = _num(data, "free_thresh", src, 0.196)
    if not (0.0 <= free <= occ <= 1.0):
        raise FileFormatError(
            f"{src}: need 0 <= free_thresh <= occupied_thresh <= 1; got free_thresh={free}, "
            f"occupied_thresh={occ}"
        )
    mode = data.get("mode", "trinary")
    if mode not in _MODES:
        raise FileFormatError(f"{src}: mode must be one of 'trinary', 'scale', 'raw'; got {mode!r}")
    image = Path(data["image"])
    if not image.is_absolute():
        image = Path(src).parent / image
    yaw = float(origin[2]) if len(origin) == 3 else 0.0
    return MapYaml(
        image=image,
        resolution_m=res,
        origin_xy=(float(origin[0]), float(origin[1])),
        origin_yaw_rad=yaw,
        negate=bool(negate_raw),
        occupied_thresh=occ,
        free_thresh=free,
        mode=mode,
    )


# --------------------------------------------------------------------------- images


def _read_image(path: Path) -> NDArray[Any]:
    import cv2

    if not path.is_file():
        raise FileFormatError(f"{path}: no such map image")
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None or img.size == 0:
        raise FileFormatError(f"{path}: not a readable image (PNG/PGM expected)")
    if img.ndim not in (2, 3):
        raise FileFormatError(f"{path}: unsupported image layout {img.shape}")
    if img.dtype != np.uint8:
        if img.dtype == np.uint16:
            img = (img // 257).astype(np.uint8)
        else:
            raise FileFormatError(f"{path}: unsupported pixel type {img.dtype}")
    return img


def classify_pixels(
    image: ArrayLike,
    *,
    negate: bool = False,
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.196,
    mode: str = "trinary",
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Occupied and free masks of a map image, in image orientation (map_server rules).

    Parameters
    ----------
    image : array_like of uint8, shape (H, W) or (H, W, C)
        Grey, BGR or BGRA pixels; channels (not alpha) are averaged.
    negate, occupied_thresh, free_thresh, mode
        As in the map_server YAML.

    Returns
    -------
    occupied, free : ndarray of bool, shape (H, W)

    Examples
    --------
    >>> occ, free = classify_pixels(np.array([[0, 205, 254]], dtype=np.uint8))
    >>> occ.tolist(), free.tolist()
    ([[True, False, False]], [[False, False, True]])
    """
    img = check_array(image, "image", ndim=(2, 3))
    check_option(mode, "mode", _MODES)
    alpha_unknown = None
    if img.ndim == 3:
        ch = img.shape[2]
        if ch == 4:
            alpha_unknown = img[:, :, 3] == 0
            img = img[:, :, :3]
        elif ch == 2:
            alpha_unknown = img[:, :, 1] == 0
            img = img[:, :, :1]
        v = img.astype(np.float64).mean(axis=2)
    elif img.dtype == np.uint8 and img.size:
        # One class per pixel value: the rule runs on the 256 values and a lookup table
        # spreads it over the image (the same masks, without three float images).
        import cv2

        occ_v, free_v = _pixel_classes(np.arange(256.0), negate, occupied_thresh, free_thresh, mode)
        src = np.ascontiguousarray(img)
        occ = cv2.LUT(src, occ_v.view(np.uint8)).view(bool)
        free = cv2.LUT(src, free_v.view(np.uint8)).view(bool)
        return occ, free
    else:
        v = img.astype(np.float64)
    occ, free = _pixel_classes(v, negate, occupied_thresh, free_thresh, mode)
    if alpha_unknown is not None:
        occ &= ~alpha_unknown
        free &= ~alpha_unknown
    return occ, free


def _pixel_classes(
    v: NDArray[np.float64], negate: bool, occupied_thresh: float, free_thresh: float, mode: str
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Occupied and free masks of pixel values ``v`` (map_server rules; free excludes occupied)."""
    if mode == "raw":
        known = v <= 100
        occ = known & (v >= occupied_thresh * 100)
        free = known & (v <= free_thresh * 100)
    else:
        p = v / 255.0 if negate else (255.0 - v) / 255.0
        occ = p > occupied_thresh
        free = p < free_thresh
    free &= ~occ
    return occ, free


def load_occupancy_map(
    path: str | os.PathLike[str],
    *,
    resolution_m: float | None = None,
    free_thresh: float | None = None,
    occupied_thresh: float | None = None,
    negate: bool | None = None,
) -> OccupancyGrid:
    """Read a ROS map_server YAML (and its image) or a bare PNG/PGM map.

    Parameters
    ----------
    path : str or path
        ``*.yaml``/``*.yml`` or an image.
    resolution_m : float, optional
        Metres per pixel of a bare image (default 0.05); not allowed with a YAML, which carries
        its own.
    free_thresh, occupied_thresh : float, optional
        For a bare image: map_server thresholds on ``p`` (``(255 - v) / 255``, or ``v / 255``
        with ``negate``) instead of the default ``v >= 250`` free, ``v <= 89`` occupied. Given
        one, the other keeps the map_server default (0.196, 0.65). Not allowed with a YAML.
    negate : bool, optional
        For a bare image: white is occupied (map_server ``negate: 1``). Not allowed with a
        YAML.

    Returns
    -------
    OccupancyGrid
        In strive orientation (the image flipped so that row 0 is the smallest y).

    Raises
    ------
    FileFormatError
        Missing or malformed file; the message names it.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    for name, val in (("free_thresh", free_thresh), ("occupied_thresh", occupied_thresh)):
        if val is not None and not (isinstance(val, int | float) and 0.0 <= val <= 1.0):
            raise InputError(f"{name} must be a probability in [0, 1]; got {val!r}")
    if suffix in (".yaml", ".yml"):
        if resolution_m is not None:
            raise InputError(
                f"{p}: resolution_m (--resolution) applies to bare images; a map_server YAML "
                "gives its own resolution"
            )
        given = [
            n
            for n, v in (
                ("free_thresh (--free-thresh)", free_thresh),
                ("occupied_thresh (--occupied-thresh)", occupied_thresh),
                ("negate (--negate)", negate),
            )
            if v is not None
        ]
        if given:
            raise InputError(
                f"{p}: {', '.join(given)} applies to bare images; a map_server YAML gives its "
                "own thresholds and negate"
            )
        try:
            text = p.read_text(encoding="utf-8")
        except FileNotFoundError as exc:
            raise FileFormatError(f"{p}: no such map file") from exc
        except (OSError, UnicodeDecodeError) as exc:
            raise FileFormatError(f"{p}: cannot read the map YAML: {exc}") from exc
        cfg = parse_map_yaml(text, source=p)
        if cfg.origin_yaw_rad != 0:
            logger.warning(
                "%s: origin yaw %.3f rad is ignored (as in most of ROS)", p, cfg.origin_yaw_rad
            )
        try:
            img = _read_image(cfg.image)
        except FileFormatError as exc:
            raise FileFormatError(f"{p}: image {exc}") from exc
        occ, free = classify_pixels(
            img,
            negate=cfg.negate,
            occupied_thresh=cfg.occupied_thresh,
            free_thresh=cfg.free_thresh,
            mode=cfg.mode,
        )
        res, origin = cfg.resolution_m, cfg.origin_xy
    elif suffix in _IMAGE_SUFFIXES:
        res = (
            DEFAULT_RESOLUTION_M
            if resolution_m is None
            else check_positive(resolution_m, "resolution_m")
        )
        img = _read_image(p)
        if free_thresh is None and occupied_thresh is None:
            # free: p < (255 - (IMAGE_FREE_MIN - 0.5)) / 255, i.e. v >= IMAGE_FREE_MIN (without
            # negate; with it, v <= 255 - IMAGE_FREE_MIN).
            ft, ot = (255.5 - IMAGE_FREE_MIN) / 255.0, 0.65
        else:
            ft = 0.196 if free_thresh is None else float(free_thresh)
            ot = 0.65 if occupied_thresh is None else float(occupied_thresh)
        if ft > ot:
            raise InputError(
                f"{p}: need free_thresh <= occupied_thresh; got free_thresh={ft:g}, "
                f"occupied_thresh={ot:g}"
            )
        occ, free = classify_pixels(img, negate=bool(negate), occupied_thresh=ot, free_thresh=ft)
        origin = (0.0, 0.0)
    else:
        raise FileFormatError(
            f"{p}: unsupported map file type {suffix or '(none)'!r}; expected a map_server "
            "YAML or a PNG/PGM image"
        )
    occ = np.ascontiguousarray(occ[::-1])
    free = np.ascontiguousarray(free[::-1])
    spec = GridSpec(origin_xy=origin, resolution_m=res, shape=occ.shape)
    return OccupancyGrid(occupied=occ, free=free, unknown=~(occ | free), spec=spec, source=p)


def save_label_png(path: str | os.PathLike[str], labels: ArrayLike, *, flip: bool = True) -> None:
    """Write a label grid as a 16-bit PNG (0 = no room).

    Parameters
    ----------
    path : str or path
        Output file (``.png``).
    labels : array_like of int, shape (H, W)
        Labels in strive orientation; values 0..65535.
    flip : bool
        Flip rows so that the PNG has image orientation (row 0 = largest y), matching the input
        map image.
    """
    import cv2

    lab = check_array(labels, "labels", ndim=2)
    if lab.size and (lab.min() < 0 or lab.max() > 65535):
        raise InputError(
            f"labels must lie in [0, 65535] for a 16-bit PNG; got [{lab.min()}, {lab.max()}]"
        )
    out = lab.astype(np.uint16)
    if flip:
        out = out[::-1]
    if not cv2.imwrite(str(path), np.ascontiguousarray(out)):
        raise FileFormatError(f"{path}: cannot write the label PNG")


def _palette(n: int) -> NDArray[np.uint8]:
    """``n + 1`` distinct BGR colours (entry 0 unused), deterministic."""
    golden = 0.618033988749895
    hues = (np.arange(n + 1) * golden) % 1.0
    import colorsys

    rgb = np.array([colorsys.hsv_to_rgb(h, 0.55, 0.95) for h in hues])
    out: NDArray[np.uint8] = (rgb[:, ::-1] * 255).astype(np.uint8)
    return out


def render_overlay(grid: OccupancyGrid, labels: ArrayLike) -> NDArray[np.uint8]:
    """BGR picture of the map with rooms tinted, in image orientation (row 0 = largest y).

    Free cells are white, occupied black, unknown grey; room cells are blended with one colour
    per label and room borders are drawn darker.
    """
    import cv2

    lab = check_array(labels, "labels", shape=grid.spec.shape)
    if lab.dtype != np.int32:  # the segmentation's labels are used as they are
        lab = check_array(lab, "labels", dtype=np.int64)
    n = int(lab.max()) if lab.size else 0
    lab = np.maximum(lab, 0, dtype=np.int32 if n < 2**28 else np.int64)
    # One colour per (label, state) with state 0 occupied, 1 unknown, 2 free, 3 room border:
    # the picture is one table lookup. Label 0 (no room) shows the grey level itself.
    state = np.add(grid.free.view(np.uint8), 1)
    np.multiply(state, ~grid.occupied, out=state)
    greys = np.array([0.0, 205.0, 255.0])
    table = np.zeros((n + 1, 4, 3), dtype=np.uint8)
    table[0, :3] = greys[:, None].astype(np.uint8)
    if n:
        pal = _palette(n).astype(np.float64)
        table[1:, :3] = (0.45 * greys[None, :, None] + 0.55 * pal[1:, None, :]).astype(np.uint8)
        table[1:, 3] = (pal[1:] * 0.5).astype(np.uint8)
        room = lab > 0
        edge = np.zeros(lab.shape, dtype=bool)
        edge[:, 1:] |= (lab[:, 1:] != lab[:, :-1]) & room[:, 1:] & room[:, :-1]
        edge[1:, :] |= (lab[1:, :] != lab[:-1, :]) & room[1:, :] & room[:-1, :]
        np.putmask(state, edge, 3)
    code = lab * 4 + state
    # The lookup gathers 4-byte BGRx colours (one word per cell: numpy's fast path for a 1-D
    # table), then the fourth byte is dropped.
    bgrx = np.zeros((table.shape[0] * 4, 4), dtype=np.uint8)
    bgrx[:, :3] = table.reshape(-1, 3)
    words = np.take(bgrx.view(np.uint32).ravel(), code[::-1])
    out: NDArray[np.uint8] = cv2.cvtColor(
        words.view(np.uint8).reshape(*words.shape, 4), cv2.COLOR_BGRA2BGR
    )
    return out


def save_overlay_png(path: str | os.PathLike[str], grid: OccupancyGrid, labels: ArrayLike) -> None:
    """Write :func:`render_overlay` as a PNG."""
    import cv2

    if not cv2.imwrite(str(path), render_overlay(grid, labels)):
        raise FileFormatError(f"{path}: cannot write the overlay PNG")
