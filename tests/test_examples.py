"""Every example runs: scripts as subprocesses, the notebook's code cells in order."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("script", "args"),
    [
        ("scene_graph_walk.py", ()),
        ("small_eval.py", ("--episodes", "1", "--max-steps", "40")),
    ],
)
def test_example_script_runs(script: str, args: tuple[str, ...], tmp_path: Path) -> None:
    extra = ("--out", str(tmp_path / "out")) if script == "small_eval.py" else ()
    r = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args, *extra],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip()


@pytest.mark.slow
def test_notebook_cells_run_in_order(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    nb = json.loads((EXAMPLES / "scene_graph_step_by_step.ipynb").read_text())
    scope: dict[str, object] = {"__name__": "__notebook__"}
    ran = 0
    for cell in nb["cells"]:
        if cell["cell_type"] != "code":
            continue
        src = "".join(cell["source"])
        src = "\n".join(line for line in src.splitlines() if not line.lstrip().startswith("%"))
        exec(compile(src, f"notebook-cell-{ran}", "exec"), scope)
        ran += 1
    assert ran >= 5
    graph = scope["graph"]
    assert len(graph.viewpoints) >= 2  # type: ignore[attr-defined]
