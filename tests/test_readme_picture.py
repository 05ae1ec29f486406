"""The README picture is what ``strive demo --out out/demo`` draws with the current code, and
the "after" pictures of docs/pictures.md are what their commands draw.

Each PNG carries the decisions it shows (``strive:decisions``) and the episode
(``strive:episode``) as text chunks. Running its command again must give the same decisions
and episode; when it does not, the picture is stale. Regenerate them with
``python scripts/make_docs_pictures.py``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
from pathlib import Path
from types import ModuleType

import pytest

from _script_loader import load_script

ROOT = Path(__file__).resolve().parents[1]
PICTURE = ROOT / "docs" / "images" / "readme-demo-map.png"
REGENERATE = "stale: rerun python scripts/make_docs_pictures.py"
SHARED = Path(os.environ.get("STRIVE_SHARED", ROOT / ".." / "shared"))


def _script() -> ModuleType:
    return load_script("make_docs_pictures")


def _chunks(path: Path) -> dict[str, str]:
    from PIL import Image

    with Image.open(path) as im:
        return dict(im.text)  # type: ignore[attr-defined]


def test_the_readme_shows_the_picture() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "](docs/images/readme-demo-map.png)" in readme
    assert "strive demo --out out/demo" in readme


def test_the_readme_picture_shows_what_the_demo_decides_now(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from strive.cli import main

    stored = _chunks(PICTURE)
    assert "strive:decisions" in stored, f"{PICTURE.name} has no decision list; {REGENERATE}"
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["demo", "--out", str(tmp_path / "demo")]) == 0
    now = _chunks(tmp_path / "demo" / "map.png")
    assert json.loads(stored["strive:episode"]) == json.loads(now["strive:episode"]), REGENERATE
    assert json.loads(stored["strive:decisions"]) == json.loads(now["strive:decisions"]), REGENERATE


@pytest.mark.parametrize("name", sorted(_script().COMMANDS))
def test_the_docs_pictures_show_what_their_commands_decide_now(name: str, tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from strive.cli import main

    args = _script().COMMANDS[name]
    procthor = SHARED / "data" / "procthor"
    if any("{procthor}" in a for a in args) and not (procthor / "houses").is_dir():
        pytest.skip(f"no ProcTHOR data in {procthor}")
    picture = ROOT / "docs" / "images" / "pictures" / f"{name}.png"
    stored = _chunks(picture)
    argv = [a.replace("{procthor}", str(procthor)) for a in args]
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["demo", *argv, "--out", str(tmp_path / "demo")]) == 0
    now = _chunks(tmp_path / "demo" / "map.png")
    for key in ("strive:episode", "strive:decisions"):
        assert json.loads(stored[key]) == json.loads(now[key]), f"{picture.name} is {REGENERATE}"
