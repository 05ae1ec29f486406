"""Build a STRIVE scene graph from a simulated walk and print the VLM prompt.

The robot starts in a procedural house, turns a full circle, walks a few steps and turns
again; every frame goes through the detector into :class:`strive.builder.SceneGraphBuilder`.
Then the graph is serialised into the paper's next-best-room prompt.

Run: ``python examples/scene_graph_walk.py [--seed 0]``
"""

from __future__ import annotations

import argparse

import numpy as np

from strive.builder import SceneGraphBuilder
from strive.policy import distance_field, penalised_room_distances
from strive.prompt import PromptContext, next_room_request
from strive.sim.detector import SIM_VOCABULARY, SimDetector
from strive.sim.episodes import generate_episodes
from strive.sim.procedural import generate_house
from strive.sim.robot import SimRobot
from strive.sim.world import ground_truth_map


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    house = generate_house(n_rooms=5, rng=np.random.default_rng(args.seed))
    gt = ground_truth_map(house)
    episode = generate_episodes(house, rng=np.random.default_rng(args.seed), gt_map=gt)[0]
    x, y, yaw = episode.start_xy_yaw
    robot = SimRobot(house, start_xy=(x, y), start_yaw_rad=yaw, gt_map=gt)
    detector = SimDetector(house, profile="perfect")
    builder = SceneGraphBuilder()

    walk = ["turn_left"] * 12 + ["move_forward"] * 6 + ["turn_left"] * 12
    obs = robot.observe()
    builder.integrate(obs, detector.detect(obs, vocabulary=SIM_VOCABULARY))
    start = builder.viewpoints.add_viewpoint((x, y), step=0)
    builder.viewpoints.mark_visited(start)
    for action in walk:
        robot.act(action)  # type: ignore[arg-type]
        obs = robot.observe()
        builder.integrate(obs, detector.detect(obs, vocabulary=SIM_VOCABULARY))
    here = obs.camera2world.xy
    graph = builder.refresh(agent_xy=here, step=len(walk))
    print(
        f"{house.house_id}: {len(graph.objects)} objects, {len(graph.viewpoints)} viewpoints, "
        f"{len(graph.rooms)} rooms, {len(graph.viewpoint_edges)} viewpoint edges"
    )

    field = distance_field(builder.map.traversable, builder.map.spec, here)
    current = builder.viewpoints.nearest_viewpoint(here)
    distances = penalised_room_distances(
        graph, field, current_viewpoint=current, steps_taken=len(walk), max_steps=500
    )
    context = PromptContext(
        target=episode.object_category,
        current_viewpoint_id=current,
        position=(round(here[0], 2), round(here[1], 2), 0.0),
        current_room_id=graph.room_of_viewpoint(current) if current is not None else None,
        trajectory=((round(x, 2), round(y, 2), 0.0), (round(here[0], 2), round(here[1], 2), 0.0)),
        steps_taken=len(walk),
    )
    request = next_room_request(graph, context, room_distances=distances)
    print("--- system prompt (first lines) ---")
    print("\n".join(request.system.strip().splitlines()[:3]))
    print("--- user message ---")
    print(request.user)


if __name__ == "__main__":
    main()
