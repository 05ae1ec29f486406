"""``import strive.sim`` loads no heavy dependency; sim imports no higher layer."""

from __future__ import annotations

import json
import subprocess
import sys


def test_import_sim_is_cheap() -> None:
    code = (
        "import json, sys\nimport strive.sim\n"
        "heavy = ('scipy', 'skimage', 'networkx', 'shapely', 'cv2', 'matplotlib')\n"
        "bad = ('strive.mapping', 'strive.layers', 'strive.policy', 'strive.builder')\n"
        "print(json.dumps(sorted(m for m in heavy + bad if m in sys.modules)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
