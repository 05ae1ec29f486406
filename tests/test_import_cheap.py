"""``import strive`` stays cheap (STYLE.md rule 11): heavy dependencies load on first use."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = (
    "scipy",
    "skimage",
    "networkx",
    "shapely",
    "cv2",
    "matplotlib",
    "ray",
    "openai",
    "google.genai",
)


def _loaded_after(statement: str) -> list[str]:
    code = (
        "import json, sys\n"
        f"{statement}\n"
        f"heavy = {HEAVY!r}\n"
        "print(json.dumps(sorted(h for h in heavy if h in sys.modules)))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    loaded: list[str] = json.loads(out.stdout.strip().splitlines()[-1])
    return loaded


@pytest.mark.parametrize(
    "statement",
    [
        "import strive",
        "import strive.core",
        "from strive import SceneGraph, Pose3D, GridSpec, Observation",
        "import strive.protocols",
    ],
)
def test_import_loads_no_heavy_dependency(statement: str) -> None:
    assert _loaded_after(statement) == []


def test_geometry_defers_shapely_cv2_skimage() -> None:
    # geometry needs numpy only at import time; cv2, shapely and skimage load inside functions.
    loaded = _loaded_after("import strive.geometry")
    assert not {"cv2", "shapely", "skimage", "matplotlib", "networkx"} & set(loaded)


def test_to_networkx_loads_networkx_on_demand() -> None:
    code = (
        "from strive import SceneGraph\n"
        "g = SceneGraph().to_networkx()\n"
        "import sys; assert 'networkx' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
