"""A detector for simulated frames that reads the rendered instance ids.

``SimDetector`` implements :class:`strive.protocols.Detector`. It needs a
:class:`~strive.sim.robot.SimObservation` (it reads ``instance_ids``, not the RGB). Profiles:

``"perfect"``
    Every instance with at least ``min_pixels`` visible pixels, its exact mask, its label
    (:func:`strive.sim.labels.label_for_type`) and confidence 1.
``"realistic"`` (seeded by ``rng``)
    One model for every category, its parameters in the data file
    ``strive/sim/data/detector_model.json`` (:class:`DetectorModel`, docs/noise.md):

    * **misses** grow with distance (logistic around ``distance_half_m``), small masks
      (``area / (area + area_half_px)``) and occlusion (visible share of the object's
      expected image area, ``v / (v + visible_half)``);
    * **confusions**: with probability ``confusion.rate`` a detection takes another label of
      a group of look-alike classes (``confusion.groups``), the same rule for all classes;
    * **false positives** at a per-frame rate on the background (a box of wall or floor
      pixels, label drawn from ``background_labels``) and on furniture (a visible object
      reported as a look-alike of its group);
    * **confidences** of true and false detections are drawn from overlapping Beta
      distributions (``true_beta``, ``false_beta``), true ones nudged by detection quality;
    * **masks** grow or shrink by a few pixels and sometimes bleed a blob of background;
    * **open-vocabulary strings**: the label is often a synonym of its category from
      :mod:`strive.core.labels` ("couch", "potted plant", "television"), sometimes plural
      or in another case. Consumers must normalise labels
      (:func:`strive.core.labels.canonical_label`); ``vocabulary`` filtering here does.

>>> from strive.sim.procedural import generate_house
>>> from strive.sim.robot import SimRobot
>>> house = generate_house(n_rooms=3, rng=np.random.default_rng(1))
>>> robot = SimRobot(house, start_xy=(1.0, 1.0), start_yaw_rad=0.8)
>>> dets = SimDetector(house).detect(robot.observe(), vocabulary=[])
>>> all(d.confidence == 1.0 and d.mask.dtype == bool for d in dets)
True
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from functools import lru_cache
from importlib import resources
from typing import Any, Literal, get_args

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, ValidationError

from strive.core._model import FrozenModel
from strive.core.checks import check_instance, check_int, check_option
from strive.core.errors import FileFormatError, InputError, InputTypeError
from strive.core.observation import Observation
from strive.protocols import Detection
from strive.sim.house import House
from strive.sim.labels import label_for_type

__all__ = [
    "PROFILES",
    "SIM_VOCABULARY",
    "DetectorModel",
    "DetectorProfile",
    "SimDetector",
    "detector_model_bytes",
    "load_detector_model",
]

DetectorProfile = Literal["perfect", "realistic"]
"""The simulated detector: ground-truth boxes, or seeded detector errors (module docstring)."""
PROFILES: tuple[DetectorProfile, ...] = get_args(DetectorProfile)

#: The AI2-THOR object types (asset database) plus those the procedural generator uses.
_THOR_TYPES = [
    "AlarmClock",
    "AluminumFoil",
    "Apple",
    "ArmChair",
    "BaseballBat",
    "BasketBall",
    "Bed",
    "Blinds",
    "Book",
    "Boots",
    "Bottle",
    "Bowl",
    "Box",
    "Bread",
    "ButterKnife",
    "CD",
    "Candle",
    "Cart",
    "CellPhone",
    "Chair",
    "Cloth",
    "ClothesDryer",
    "CoffeeMachine",
    "CoffeeTable",
    "CounterTop",
    "CreditCard",
    "Cup",
    "Desk",
    "DeskLamp",
    "Desktop",
    "DiningTable",
    "DishSponge",
    "DogBed",
    "Doorframe",
    "Doorway",
    "Dresser",
    "Dumbbell",
    "Egg",
    "Faucet",
    "FloorLamp",
    "Footstool",
    "Fork",
    "Fridge",
    "GarbageBag",
    "GarbageCan",
    "HandTowel",
    "HandTowelHolder",
    "HousePlant",
    "Kettle",
    "KeyChain",
    "Knife",
    "Ladle",
    "Laptop",
    "LaundryHamper",
    "Lettuce",
    "LightSwitch",
    "Microwave",
    "Mug",
    "Newspaper",
    "Ottoman",
    "Painting",
    "Pan",
    "PaperTowelRoll",
    "Pen",
    "Pencil",
    "PepperShaker",
    "Pillow",
    "Plate",
    "Plunger",
    "Pot",
    "Potato",
    "RemoteControl",
    "RoomDecor",
    "Safe",
    "SaltShaker",
    "ScrubBrush",
    "ShelvingUnit",
    "ShowerCurtain",
    "ShowerHead",
    "SideTable",
    "Sink",
    "SoapBar",
    "SoapBottle",
    "Sofa",
    "Spatula",
    "Spoon",
    "SprayBottle",
    "Statue",
    "Stool",
    "TVStand",
    "TableTopDecor",
    "TeddyBear",
    "Television",
    "TennisRacket",
    "TissueBox",
    "Toaster",
    "Toilet",
    "ToiletPaper",
    "ToiletPaperHanger",
    "Tomato",
    "Towel",
    "TowelHolder",
    "VacuumCleaner",
    "Vase",
    "WashingMachine",
    "Watch",
    "WateringCan",
    "Window",
    "WineBottle",
]

#: Every label the simulated detector can emit (sorted).
SIM_VOCABULARY: tuple[str, ...] = tuple(sorted({label_for_type(t) for t in _THOR_TYPES}))


class _Detection(FrozenModel):
    p_max: float = Field(gt=0.0, le=1.0)
    distance_half_m: float = Field(gt=0.0)
    distance_width_m: float = Field(gt=0.0)
    area_half_px: float = Field(gt=0.0)
    visible_half: float = Field(gt=0.0)


class _Confidence(FrozenModel):
    true_beta: tuple[float, float]
    false_beta: tuple[float, float]
    quality_weight: float = Field(ge=0.0, le=1.0)


class _Confusion(FrozenModel):
    rate: float = Field(ge=0.0, le=1.0)
    groups: tuple[tuple[str, ...], ...]


class _FalsePositives(FrozenModel):
    background_rate: float = Field(ge=0.0)
    background_labels: dict[str, float]
    furniture_rate: float = Field(ge=0.0)
    min_box_px: int = Field(ge=1)
    max_box_px: int = Field(ge=1)


class _Mask(FrozenModel):
    grow_px: tuple[int, int]
    blob_rate: float = Field(ge=0.0, le=1.0)
    blob_radius_px: tuple[int, int]


class _Phrases(FrozenModel):
    synonym_rate: float = Field(ge=0.0, le=1.0)
    plural_rate: float = Field(ge=0.0, le=1.0)
    title_case_rate: float = Field(ge=0.0, le=1.0)
    upper_case_rate: float = Field(ge=0.0, le=1.0)


class DetectorModel(FrozenModel):
    """The realistic detector's parameters (``strive/sim/data/detector_model.json``)."""

    format: Literal["strive.detector_model"]
    version: Literal[1]
    about: str = ""
    detection: _Detection
    confidence: _Confidence
    confusion: _Confusion
    false_positives: _FalsePositives
    mask: _Mask
    phrases: _Phrases

    def lookalikes(self, label: str) -> tuple[str, ...]:
        """Other labels of every confusion group that holds ``label`` (sorted)."""
        out = {x for g in self.confusion.groups if label in g for x in g}
        out.discard(label)
        return tuple(sorted(out))


def detector_model_bytes() -> bytes:
    """The bytes of the shipped detector model file (hashed into ``noise_sha256``)."""
    return resources.files("strive.sim").joinpath("data", "detector_model.json").read_bytes()


@lru_cache(maxsize=1)
def _default_model() -> DetectorModel:
    return _parse_model(detector_model_bytes(), "strive/sim/data/detector_model.json")


def _parse_model(data: bytes, where: str) -> DetectorModel:
    try:
        doc: Any = json.loads(data)
        return DetectorModel.model_validate(doc)
    except json.JSONDecodeError as exc:
        raise FileFormatError(f"{where}: not valid JSON ({exc.msg})") from None
    except ValidationError as exc:
        first = exc.errors()[0]
        loc = ".".join(str(v) for v in first["loc"])
        raise FileFormatError(f"{where}: {loc}: {first['msg']}") from None


def load_detector_model(path: str | None = None) -> DetectorModel:
    """Read a detector model file; ``None`` reads the one shipped with the package."""
    if path is None:
        return _default_model()
    from pathlib import Path

    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise FileFormatError(f"{path}: cannot read detector model ({exc})") from None
    return _parse_model(data, str(path))


def _instance_boxes(
    ids: NDArray[np.int32],
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Pixel count and bounding box of every positive id of an instance render.

    The render is read as runs of equal ids along its rows (one pass over the pixels), and
    counts and boxes are reduced over the runs; ids of 0 and below are background.

    Parameters
    ----------
    ids : ndarray of int32, shape (H, W)
        Instance id per pixel.

    Returns
    -------
    counts : ndarray of int64, shape (K + 1,)
        Pixels per id ``0 .. K`` (``K`` the largest id; ``counts[0]`` is 0).
    boxes : ndarray of int64, shape (K + 1, 4)
        ``(row_start, row_stop, col_start, col_stop)`` per id, the slices
        :func:`scipy.ndimage.find_objects` gives; rows of absent ids are meaningless.

    Examples
    --------
    >>> ids = np.array([[0, 2, 2], [-1, 2, 0], [1, 0, 0]], dtype=np.int32)
    >>> counts, boxes = _instance_boxes(ids)
    >>> counts.tolist(), boxes[2].tolist(), boxes[1].tolist()
    ([0, 1, 3], [0, 2, 1, 3], [2, 3, 0, 1])
    """
    h, w = ids.shape
    flat = ids.ravel()
    start = np.empty((h, w), dtype=bool)
    start[:, 0] = True
    np.not_equal(ids[:, 1:], ids[:, :-1], out=start[:, 1:])
    s = np.flatnonzero(start)
    e = np.empty_like(s)
    e[:-1] = s[1:]
    e[-1] = h * w
    val = flat[s].astype(np.int64)
    pos = val > 0
    s, e, val = s[pos], e[pos], val[pos]
    n = int(val.max()) + 1 if val.size else 1
    counts = np.zeros(n, dtype=np.int64)
    np.add.at(counts, val, e - s)
    row = s // w
    boxes = np.empty((n, 4), dtype=np.int64)
    boxes[:, 0] = boxes[:, 2] = h * w
    boxes[:, 1] = boxes[:, 3] = -1
    np.minimum.at(boxes[:, 0], val, row)
    np.maximum.at(boxes[:, 1], val, row + 1)
    np.minimum.at(boxes[:, 2], val, s - row * w)
    np.maximum.at(boxes[:, 3], val, e - row * w)
    return counts, boxes


def _median(values: NDArray[np.float32]) -> float:
    """``float(np.median(values))`` of a non-empty array without NaN, from one partition.

    :func:`numpy.median` partitions at the middle (and at the end, to look for NaN) and averages
    the middle one or two elements in the array's dtype; this does the same arithmetic.
    """
    n = values.shape[0]
    half = n // 2
    if n % 2:
        return float(np.partition(values, half)[half])
    part = np.partition(values, (half - 1, half))
    return float((part[half - 1] + part[half]) / 2)


class SimDetector:
    """Detections from the instance render of a :class:`~strive.sim.robot.SimObservation`.

    Parameters
    ----------
    house : House
        The house being rendered (labels come from its objects).
    profile : {"perfect", "realistic"}
    rng : numpy.random.Generator, optional
        Required by the realistic profile.
    min_pixels : int
        Smallest mask reported.
    model : DetectorModel, optional
        Parameters of the realistic profile (default: the shipped file).
    """

    def __init__(
        self,
        house: House,
        *,
        profile: DetectorProfile = "perfect",
        rng: np.random.Generator | None = None,
        min_pixels: int = 50,
        model: DetectorModel | None = None,
    ) -> None:
        check_instance(house, "house", House)
        self.house = house
        self.profile: DetectorProfile = check_option(profile, "profile", PROFILES)
        if profile == "realistic" and rng is None:
            raise InputError(
                "profile 'realistic' needs an rng: pass rng=np.random.default_rng(seed)"
            )
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise InputTypeError(f"rng must be a numpy.random.Generator; got {type(rng).__name__}")
        self.rng = rng
        self.min_pixels = check_int(min_pixels, "min_pixels", minimum=1)
        self._labels = {o.instance_id: o.label for o in house.objects}
        self._types = {o.instance_id: o.object_type for o in house.objects}
        self._sizes = {o.instance_id: o.size for o in house.objects}
        self._wanted_key: frozenset[str] | None = None
        self._wanted_c: set[str] = set()
        if model is not None and not isinstance(model, DetectorModel):
            raise InputTypeError(f"model must be a DetectorModel; got {type(model).__name__}")
        self.model = (
            model if model is not None else (_default_model() if profile == "realistic" else None)
        )

    @property
    def vocabulary(self) -> tuple[str, ...]:
        """Every label this detector can emit (:data:`SIM_VOCABULARY`)."""
        return SIM_VOCABULARY

    def detect(self, observation: Observation, *, vocabulary: Sequence[str]) -> list[Detection]:
        """Detections in ``observation``, highest confidence first.

        Parameters
        ----------
        observation : SimObservation
            A frame from :class:`~strive.sim.robot.SimRobot` (needs ``instance_ids``).
        vocabulary : sequence of str
            Labels to report; empty means every label.

        Returns
        -------
        list of Detection
        """
        ids = getattr(observation, "instance_ids", None)
        if not isinstance(observation, Observation) or not isinstance(ids, np.ndarray):
            raise InputTypeError(
                "SimDetector needs a SimObservation (with instance_ids) from SimRobot; got "
                f"{type(observation).__name__}"
            )
        if isinstance(vocabulary, str):
            raise InputTypeError("vocabulary must be a sequence of labels, not one string")
        wanted = set(vocabulary)
        h, w = ids.shape
        counts, boxes = _instance_boxes(ids)
        # instances large enough, in increasing id order (the realistic profile's draw order)
        shown = [
            (k, (slice(int(b[0]), int(b[1])), slice(int(b[2]), int(b[3]))))
            for k in np.flatnonzero(counts >= self.min_pixels).tolist()
            if k in self._labels
            for b in (boxes[k],)
        ]
        out: list[Detection] = []
        if self.profile == "realistic":
            assert self.rng is not None
            assert self.model is not None
            return self._realistic(observation, ids, counts, shown, wanted)
        for k, sl in shown:
            sub = ids[sl] == k
            label = self._labels[k]
            if wanted and label not in wanted:
                continue
            mask = np.zeros((h, w), dtype=bool)
            mask[sl] = sub
            box = Detection.box_of(sub, sl[0].start, sl[1].start)
            out.append(Detection(mask=mask, label=label, confidence=1.0, box_xyxy=box))
        out.sort(key=lambda d: -d.confidence)
        return out

    def _realistic(
        self,
        observation: Observation,
        ids: NDArray[np.int32],
        counts: NDArray[np.int64],
        shown: Sequence[tuple[int, tuple[slice, slice]]],
        wanted: set[str],
    ) -> list[Detection]:
        from strive.core.labels import canonical_label

        rng = self.rng
        model = self.model
        assert rng is not None
        assert model is not None
        depth = observation.depth
        fx = float(observation.intrinsics.fx)
        key = frozenset(wanted)
        if key != self._wanted_key:
            self._wanted_key, self._wanted_c = key, {canonical_label(v) for v in wanted}
        wanted_c = self._wanted_c
        det = model.detection
        reports: list[tuple[NDArray[np.bool_], int, tuple[int, int, int, int] | None, str, float]]
        reports = []
        visible = [k for k, _ in shown]
        boxes = dict(shown)
        for kk, sl in shown:
            sub = ids[sl] == kk
            d_sub = depth[sl][sub]
            valid = d_sub[d_sub > 0]
            dist = _median(valid) if valid.size else det.distance_half_m + 2.0
            area = float(counts[kk])
            sx, sy, sz = self._sizes[kk]
            expected = (fx / max(dist, 0.3)) ** 2 * max(sx, sy) * sz
            vis = min(1.0, area / max(expected, 1.0))
            p_dist = 1.0 / (1.0 + math.exp((dist - det.distance_half_m) / det.distance_width_m))
            p_area = area / (area + det.area_half_px)
            p_vis = (1.0 + det.visible_half) * vis / (vis + det.visible_half)
            quality = p_dist * p_area * min(1.0, p_vis)
            if rng.random() >= det.p_max * quality:
                continue
            label = self._labels[kk]
            others = model.lookalikes(label)
            true_det = True
            if others and rng.random() < model.confusion.rate:
                label = others[int(rng.integers(len(others)))]
                true_det = False
            conf = self._confidence(true_det, quality)
            reports.append((*self._bleed(ids, kk, sl, rng), label, conf))
        fp = model.false_positives
        if visible and rng.random() < fp.furniture_rate:
            kk = visible[int(rng.integers(len(visible)))]
            others = model.lookalikes(self._labels[kk])
            if others:
                label = others[int(rng.integers(len(others)))]
                bled = self._bleed(ids, kk, boxes[kk], rng)
                reports.append((*bled, label, self._confidence(False, 0)))
        if rng.random() < fp.background_rate:
            box = self._background_box(ids, depth, rng)
            if box is not None:
                names = sorted(fp.background_labels)
                p = np.array([fp.background_labels[n] for n in names], dtype=np.float64)
                label = names[int(rng.choice(len(names), p=p / p.sum()))]
                reports.append((*box, label, self._confidence(False, 0)))
        out: list[Detection] = []
        for mask, n_px, bbox, label, conf in reports:
            if wanted_c and canonical_label(label) not in wanted_c:
                continue
            if n_px < self.min_pixels:
                continue
            phrase = self._phrase(label)
            out.append(Detection(mask=mask, label=phrase, confidence=conf, box_xyxy=bbox))
        out.sort(key=lambda d: -d.confidence)
        return out

    def _confidence(self, true_det: bool, quality: float) -> float:
        rng = self.rng
        cm = self.model.confidence if self.model is not None else None
        assert rng is not None
        assert cm is not None
        a, b = cm.true_beta if true_det else cm.false_beta
        c = float(rng.beta(a, b))
        if true_det:
            c = (1.0 - cm.quality_weight) * c + cm.quality_weight * quality
        return min(0.99, max(0.05, c))  # np.clip's result for a number, without its overhead

    def _phrase(self, label: str) -> str:
        """An open-vocabulary string for ``label`` (synonym, plural, case)."""
        from strive.core.labels import default_label_table

        rng = self.rng
        ph = self.model.phrases if self.model is not None else None
        assert rng is not None
        assert ph is not None
        table = default_label_table()
        cat = table.category(label)
        text = label.replace("_", " ")
        if cat is not None and rng.random() < ph.synonym_rate:
            syn = table.synonyms(cat)
            if syn:
                text = syn[int(rng.integers(len(syn)))]
        if rng.random() < ph.plural_rate and not text.endswith("s"):
            text += "es" if text.endswith(("sh", "ch", "x")) else "s"
        r = rng.random()
        if r < ph.upper_case_rate:
            text = text.upper()
        elif r < ph.upper_case_rate + ph.title_case_rate:
            text = text.title()
        return text

    def _background_box(
        self, ids: NDArray[np.int32], depth: NDArray[np.float32], rng: np.random.Generator
    ) -> tuple[NDArray[np.bool_], int, tuple[int, int, int, int] | None] | None:
        """A random box of background (wall or floor) pixels with depth, its pixel count and
        its box, or None."""
        fp = self.model.false_positives if self.model is not None else None
        assert fp is not None
        h, w = ids.shape
        bw = int(rng.integers(fp.min_box_px, fp.max_box_px + 1))
        bh = int(rng.integers(fp.min_box_px, fp.max_box_px + 1))
        r0 = int(rng.integers(0, max(1, h - bh)))
        c0 = int(rng.integers(0, max(1, w - bw)))
        mask = np.zeros((h, w), dtype=bool)
        win = (ids[r0 : r0 + bh, c0 : c0 + bw] == 0) & (depth[r0 : r0 + bh, c0 : c0 + bw] > 0)
        if win.mean() < 0.5:
            return None
        mask[r0 : r0 + bh, c0 : c0 + bw] = win
        return mask, int(np.count_nonzero(win)), Detection.box_of(win, r0, c0)

    def _bleed(
        self, ids: NDArray[np.int32], k: int, sl: tuple[slice, ...], rng: np.random.Generator
    ) -> tuple[NDArray[np.bool_], int, tuple[int, int, int, int] | None]:
        """The mask of instance ``k``, grown or shrunk by a few pixels, maybe with a blob of
        background attached at a random boundary pixel, its pixel count and its box."""
        import cv2

        mm = self.model.mask if self.model is not None else None
        lo, hi = mm.grow_px if mm is not None else (-2, 2)
        pad = max(abs(lo), abs(hi)) + 1 + (mm.blob_radius_px[1] if mm is not None else 0)
        h, w = ids.shape
        r0, r1 = max(0, sl[0].start - pad), min(h, sl[0].stop + pad)
        c0, c1 = max(0, sl[1].start - pad), min(w, sl[1].stop + pad)
        sub = (ids[r0:r1, c0:c1] == k).astype(np.uint8)
        op = int(rng.integers(lo, hi + 1))
        if op:
            kernel = np.ones((3, 3), np.uint8)
            fn = cv2.dilate if op > 0 else cv2.erode
            sub = fn(sub, kernel, iterations=abs(op))
        if mm is not None and rng.random() < mm.blob_rate:
            rr, cc = np.nonzero(sub)
            if rr.size:
                i = int(rng.integers(rr.size))
                radius = int(rng.integers(mm.blob_radius_px[0], mm.blob_radius_px[1] + 1))
                cv2.circle(sub, (int(cc[i]), int(rr[i])), radius, 1, thickness=-1)
        mask = np.zeros((h, w), dtype=bool)
        mask[r0:r1, c0:c1] = sub.astype(bool)
        return mask, int(np.count_nonzero(sub)), Detection.box_of(sub, r0, c0)
