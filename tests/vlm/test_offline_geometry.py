"""The offline reasoner weighs the 3-D box of a detection: flat wall objects are pictures."""

from __future__ import annotations

import numpy as np

from strive.prompt import PromptContext, reverification_request, verification_request
from strive.vlm import OfflineReasoner

IMAGE = np.zeros((48, 64, 3), np.uint8)


def _ask(
    target: str,
    centre: tuple[float, float, float],
    size: tuple[float, float, float],
    *,
    second_look: bool = True,
) -> bool:
    ctx = PromptContext(target=target, position=(0.0, 0.0, 0.0))
    build = reverification_request if second_look else verification_request
    req = build(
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


def test_shape_alone_rejects_nothing() -> None:
    # a plant on a shelf seen head-on shows one face; without the depth around it the flat,
    # high box says nothing
    assert _ask("plant", (2.0, 1.0, 1.3), (0.4, 0.0, 0.6), second_look=False)
    assert _ask("plant", (2.0, 1.0, 1.5), (0.8, 0.03, 0.6))


def test_a_plant_on_the_floor_passes() -> None:
    assert _ask("plant", (2.0, 1.0, 0.4), (0.4, 0.4, 0.8))


def test_a_wall_mounted_tv_passes() -> None:
    assert _ask("tv_monitor", (2.0, 1.0, 1.4), (1.1, 0.05, 0.65))


def _bathroom_graph():  # type: ignore[no-untyped-def]
    from strive.core import (
        ObjectNode,
        ObjectViewpointEdge,
        RoomNode,
        RoomViewpointEdge,
        SceneGraph,
        ViewpointNode,
    )

    objs = tuple(
        ObjectNode(id=i, label=lab, confidence=0.9, position=(1.0 + i * 0.3, 1.0, 0.5))
        for i, lab in enumerate(["sink", "toilet paper", "towel holder", "shower curtain"])
    )
    vps = (
        ViewpointNode(id=0, position=(1.0, 1.0, 0.0), visited=True),
        ViewpointNode(id=1, position=(2.0, 1.5, 0.0), has_frontier=True),
    )
    return SceneGraph(
        objects=objs,
        viewpoints=vps,
        rooms=(
            RoomNode(
                id=0, polygon=((0, 0), (3, 0), (3, 3), (0, 3)), area_m2=9.0, centroid=(1.5, 1.5)
            ),
        ),
        object_viewpoint_edges=tuple(
            ObjectViewpointEdge(object_id=o.id, viewpoint_id=0) for o in objs
        ),
        room_viewpoint_edges=(
            RoomViewpointEdge(room_id=0, viewpoint_id=0),
            RoomViewpointEdge(room_id=0, viewpoint_id=1),
        ),
    )


def _keep_exploring(target: str) -> bool:
    from strive.prompt import early_stop_request

    g = _bathroom_graph()
    ctx = PromptContext(
        target=target, position=(1.0, 1.0, 0.0), current_viewpoint_id=0, current_room_id=0
    )
    reply = OfflineReasoner().complete(
        early_stop_request(g, ctx, room_id=0, room_distances={0: 0.0})
    )
    assert reply.parsed is not None
    return bool(reply.parsed["continue_exploring"])


def test_early_stop_weighs_what_the_explored_part_did_not_show() -> None:
    # a bathroom may still hide a toilet behind its occlusions; it is no place for a bed
    assert _keep_exploring("toilet")
    assert not _keep_exploring("bed")


def _ask_behind(behind: float, *, centre_z: float = 1.5) -> bool:
    ctx = PromptContext(target="plant", position=(0.0, 0.0, 0.0))
    req = verification_request(
        ctx,
        image=IMAGE,
        box_xyxy=(10, 10, 30, 30),
        label="plant",
        object_id=3,
        confidence=0.9,
        object_box=((2.0, 1.0, centre_z), (0.6, 0.02, 0.5)),
        depth_contrast_m=behind,
    )
    assert '"depth_behind"' in req.user
    reply = OfflineReasoner().complete(req)
    assert reply.parsed is not None
    return bool(reply.parsed["is_target"])


def test_a_flat_detection_coplanar_with_the_wall_is_a_picture_at_first_sight() -> None:
    assert not _ask_behind(0.01)


def test_a_flat_looking_detection_standing_in_front_of_its_surroundings_passes() -> None:
    assert _ask_behind(0.8)


def test_a_flat_looking_plant_on_a_counter_is_no_picture() -> None:
    # bottom at 0.85 m: furniture height, not where pictures hang
    assert _ask_behind(0.01, centre_z=1.1)
