"""A detector for simulated frames that reads the rendered instance ids.

``SimDetector`` implements :class:`strive.protocols.Detector`. It needs a
:class:`~strive.sim.robot.SimObservation` (it reads ``instance_ids``, not the RGB). Profiles:

``"perfect"``
    Every instance with at least ``min_pixels`` visible pixels, its exact mask, its label
    (:func:`strive.sim.labels.label_for_type`) and confidence 1.
``"realistic"`` (seeded by ``rng``)
    The chance of a detection falls with distance (median valid depth of the mask; beyond the
    depth range counts as 6 m) and with small masks: about 0.95 for a chair 2 m away, 0.6 at
    4 m, lower for small objects. Similar classes are confused (sofa↔arm chair, chair↔stool,
    tv_monitor↔laptop, bed↔sofa rarely), a quarter of the paintings depict plants and are often
    reported as ``"plant"`` (a false positive), masks bleed or shrink by one or two pixels, and
    confidences are lower and noisy.

>>> from strive.sim.procedural import generate_house
>>> from strive.sim.robot import SimRobot
>>> house = generate_house(n_rooms=3, rng=np.random.default_rng(1))
>>> robot = SimRobot(house, start_xy=(1.0, 1.0), start_yaw_rad=0.8)
>>> dets = SimDetector(house).detect(robot.observe(), vocabulary=[])
>>> all(d.confidence == 1.0 and d.mask.dtype == bool for d in dets)
True
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from strive.core.checks import check_int, check_option
from strive.core.errors import InputError, InputTypeError
from strive.core.observation import Observation
from strive.protocols import Detection
from strive.sim.house import House
from strive.sim.labels import label_for_type

__all__ = ["CONFUSIONS", "PROFILES", "SIM_VOCABULARY", "DetectorProfile", "SimDetector"]

DetectorProfile = Literal["perfect", "realistic"]
PROFILES: tuple[DetectorProfile, ...] = ("perfect", "realistic")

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

#: label -> ((confused label, probability per detection), ...) for the realistic profile.
CONFUSIONS: dict[str, tuple[tuple[str, float], ...]] = {
    "sofa": (("arm chair", 0.07), ("bed", 0.02)),
    "arm chair": (("sofa", 0.08), ("chair", 0.05)),
    "chair": (("stool", 0.06), ("arm chair", 0.04)),
    "stool": (("chair", 0.1),),
    "tv_monitor": (("laptop", 0.05),),
    "laptop": (("tv_monitor", 0.08),),
    "bed": (("sofa", 0.02),),
    "dining table": (("coffee table", 0.05), ("desk", 0.05)),
    "coffee table": (("side table", 0.06),),
    "side table": (("coffee table", 0.05),),
    "desk": (("dining table", 0.06),),
}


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
    """

    def __init__(
        self,
        house: House,
        *,
        profile: DetectorProfile = "perfect",
        rng: np.random.Generator | None = None,
        min_pixels: int = 50,
    ) -> None:
        if not isinstance(house, House):
            raise InputTypeError(f"house must be a House; got {type(house).__name__}")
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
        from scipy import ndimage

        ids = getattr(observation, "instance_ids", None)
        if not isinstance(observation, Observation) or not isinstance(ids, np.ndarray):
            raise InputTypeError(
                "SimDetector needs a SimObservation (with instance_ids) from SimRobot; got "
                f"{type(observation).__name__}"
            )
        if isinstance(vocabulary, str):
            raise InputTypeError("vocabulary must be a sequence of labels, not one string")
        wanted = set(vocabulary)
        depth = observation.depth
        h, w = ids.shape
        counts = np.bincount(ids.ravel().clip(min=0))
        slices = ndimage.find_objects(ids.clip(min=0))
        out: list[Detection] = []
        realistic = self.profile == "realistic"
        rng = self.rng
        for k in np.flatnonzero(counts >= self.min_pixels):
            if k == 0 or k not in self._labels or slices[k - 1] is None:
                continue
            sl = slices[k - 1]
            sub = ids[sl] == k
            label = self._labels[int(k)]
            if not realistic:
                if wanted and label not in wanted:
                    continue
                mask = np.zeros((h, w), dtype=bool)
                mask[sl] = sub
                out.append(Detection(mask=mask, label=label, confidence=1.0))
                continue
            assert rng is not None
            d_sub = depth[sl][sub]
            valid = d_sub[d_sub > 0]
            dist = float(np.median(valid)) if valid.size else 6.0
            area = int(counts[k])
            p_dist = float(np.clip(1.0 - (dist - 2.5) / 4.5, 0.15, 1.0))
            p_area = float(min(1.0, np.sqrt(area / 1500.0)))
            quality = p_dist * p_area
            reports: list[tuple[str, float]] = []
            if rng.random() < 0.96 * quality:
                lab = label
                conf = 0.5 + 0.4 * quality + float(rng.normal(0.0, 0.07))
                r = float(rng.random())
                acc = 0.0
                for other, p in CONFUSIONS.get(label, ()):
                    acc += p
                    if r < acc:
                        lab, conf = other, conf * 0.85
                        break
                reports.append((lab, conf))
            if self._types[int(k)] == "Painting" and int(k) % 4 == 0 and rng.random() < 0.5:
                reports.append(("plant", 0.3 + 0.3 * float(rng.random())))
            for lab, conf in reports:
                if wanted and lab not in wanted:
                    continue
                mask = self._bleed(ids, int(k), sl, rng)
                if mask.sum() < self.min_pixels:
                    continue
                out.append(
                    Detection(mask=mask, label=lab, confidence=float(np.clip(conf, 0.05, 0.99)))
                )
        out.sort(key=lambda d: -d.confidence)
        return out

    @staticmethod
    def _bleed(
        ids: NDArray[np.int32], k: int, sl: tuple[slice, ...], rng: np.random.Generator
    ) -> NDArray[np.bool_]:
        """The mask of instance ``k``, grown or shrunk by 0–2 pixels at random."""
        import cv2

        h, w = ids.shape
        r0, r1 = max(0, sl[0].start - 3), min(h, sl[0].stop + 3)
        c0, c1 = max(0, sl[1].start - 3), min(w, sl[1].stop + 3)
        sub = (ids[r0:r1, c0:c1] == k).astype(np.uint8)
        op = int(rng.integers(-2, 3))
        if op:
            kernel = np.ones((3, 3), np.uint8)
            fn = cv2.dilate if op > 0 else cv2.erode
            sub = fn(sub, kernel, iterations=abs(op))
        mask = np.zeros((h, w), dtype=bool)
        mask[r0:r1, c0:c1] = sub.astype(bool)
        return mask
