"""The offline reasoner weighs the 3-D box of a detection: flat wall objects are pictures."""

from __future__ import annotations

import numpy as np

from strive.prompt import PromptContext, verification_request
from strive.vlm import OfflineReasoner

IMAGE = np.zeros((48, 64, 3), np.uint8)


def _ask(target: str, centre: tuple[float, float, float], size: tuple[float, float, float]) -> bool:
    ctx = PromptContext(target=target, position=(0.0, 0.0, 0.0))
    req = verification_request(
        ctx,
        image=IMAGE,
        box_xyxy=(10, 10, 30, 30),
        label=target,
        object_id=3,
        confidence=0.9,
        room_labels=("sofa", "tv stand"),
        object_box=(centre, size),
    )
    assert '"bottom_height"' in req.user
    reply = OfflineReasoner().complete(req)
    return bool(reply.parsed["is_target"] if reply.parsed else '"is_target": true' in reply.text)


def test_a_plant_hanging_flat_on_a_wall_is_rejected() -> None:
    assert not _ask("plant", (2.0, 1.0, 1.5), (0.8, 0.03, 0.6))


def test_a_plant_on_the_floor_passes() -> None:
    assert _ask("plant", (2.0, 1.0, 0.4), (0.4, 0.4, 0.8))


def test_a_wall_mounted_tv_passes() -> None:
    assert _ask("tv_monitor", (2.0, 1.0, 1.4), (1.1, 0.05, 0.65))
