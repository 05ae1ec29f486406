"""Built-in 2.5-D simulator over ProcTHOR and procedural houses.

Submodules: :mod:`~strive.sim.house` (value types), :mod:`~strive.sim.procthor` (loader),
:mod:`~strive.sim.procedural` (generator), :mod:`~strive.sim.world` (ground-truth grid and
geodesics), :mod:`~strive.sim.render` (RGB-D + instance ids), :mod:`~strive.sim.robot`
(:class:`SimRobot`), :mod:`~strive.sim.detector` (:class:`SimDetector`),
:mod:`~strive.sim.episodes` (ObjectNav episodes) and :mod:`~strive.sim.labels`.
Importing :mod:`strive.sim` loads only numpy and pydantic-level dependencies.
"""

from strive.sim.detector import SIM_VOCABULARY, SimDetector
from strive.sim.episodes import Episode, GoalOracle, generate_episodes, load_episodes, save_episodes
from strive.sim.house import House, HouseRoom, SimObject, Wall, WallHole
from strive.sim.labels import HM3D_CATEGORIES, TYPE_TO_CATEGORY, label_for_type
from strive.sim.procedural import generate_house
from strive.sim.procthor import count_procthor_houses, iter_procthor_houses, load_procthor_houses
from strive.sim.render import RenderedFrame, Renderer
from strive.sim.robot import ActuationNoise, RobotTruth, SimObservation, SimRobot
from strive.sim.world import GroundTruthMap, geodesic_distance_field, ground_truth_map

__all__ = [
    "HM3D_CATEGORIES",
    "SIM_VOCABULARY",
    "TYPE_TO_CATEGORY",
    "ActuationNoise",
    "Episode",
    "GoalOracle",
    "GroundTruthMap",
    "House",
    "HouseRoom",
    "RenderedFrame",
    "Renderer",
    "RobotTruth",
    "SimDetector",
    "SimObject",
    "SimObservation",
    "SimRobot",
    "Wall",
    "WallHole",
    "count_procthor_houses",
    "generate_episodes",
    "generate_house",
    "geodesic_distance_field",
    "ground_truth_map",
    "iter_procthor_houses",
    "label_for_type",
    "load_episodes",
    "load_procthor_houses",
    "save_episodes",
]
