"""Occupancy map files: ROS map_server YAML (negate, thresholds, origin, modes), images, labels."""

from __future__ import annotations

import builtins
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from strive.core.errors import FileFormatError, InputError
from strive.core.grid import GridSpec
from strive.io.occupancy import (
    OccupancyGrid,
    classify_pixels,
    load_occupancy_map,
    parse_map_yaml,
    render_overlay,
    save_label_png,
)

YAML = """\
image: {image}
resolution: 0.1
origin: [-2.0, 3.5, 0.0]
negate: {negate}
occupied_thresh: 0.65
free_thresh: 0.196
"""


def _image() -> np.ndarray:
    """3 x 4 map: top row occupied (black), middle unknown (205), bottom free (254)."""
    img = np.full((3, 4), 205, dtype=np.uint8)
    img[0] = 0
    img[2] = 254
    img[2, 3] = 0
    return img


def _write(tmp_path: Path, img: np.ndarray, text: str, name: str = "map.pgm") -> Path:
    assert cv2.imwrite(str(tmp_path / name), img)
    y = tmp_path / "map.yaml"
    y.write_text(text, encoding="utf-8")
    return y


def test_yaml_orientation_origin_and_classes(tmp_path: Path) -> None:
    y = _write(tmp_path, _image(), YAML.format(image="map.pgm", negate=0))
    grid = load_occupancy_map(y)
    assert grid.spec.origin_xy == (-2.0, 3.5)
    assert grid.spec.resolution_m == 0.1
    assert grid.spec.shape == (3, 4)
    # Image row 0 (top) is the largest y: strive row 2.
    assert grid.occupied[2].all()
    assert grid.unknown[1].all()
    np.testing.assert_array_equal(grid.free[0], [True, True, True, False])
    assert grid.occupied[0, 3]
    assert not (grid.occupied & grid.free).any()
    np.testing.assert_array_equal(grid.unknown, ~(grid.occupied | grid.free))
    assert grid.source == y


def test_yaml_negate_swaps_black_and_white(tmp_path: Path) -> None:
    y = _write(tmp_path, _image(), YAML.format(image="map.pgm", negate=1))
    grid = load_occupancy_map(y)
    assert grid.free[2].all()  # black is free when negated
    np.testing.assert_array_equal(grid.occupied[0], [True, True, True, False])


def test_thresholds() -> None:
    img = np.array([[0, 80, 100, 200, 210, 255]], dtype=np.uint8)
    occ, free = classify_pixels(img)
    # p = (255 - v) / 255: 1.0, 0.69, 0.61, 0.22, 0.18, 0.0
    assert occ.tolist() == [[True, True, False, False, False, False]]
    assert free.tolist() == [[False, False, False, False, True, True]]
    occ, free = classify_pixels(img, occupied_thresh=0.9, free_thresh=0.5)
    assert occ.tolist() == [[True, False, False, False, False, False]]
    assert free.tolist() == [[False, False, False, True, True, True]]
    occ, free = classify_pixels(np.array([[0, 30, 65, 100, 255]], dtype=np.uint8), mode="raw")
    assert occ.tolist() == [[False, False, True, True, False]]
    assert free.tolist() == [[True, False, False, False, False]]
    with pytest.raises(InputError, match="mode must be one of"):
        classify_pixels(img, mode="fuzzy")


def test_colour_and_alpha_pixels() -> None:
    img = np.zeros((1, 3, 4), dtype=np.uint8)
    img[0, 0] = (255, 255, 255, 255)
    img[0, 1] = (255, 255, 255, 0)  # transparent: unknown
    img[0, 2] = (0, 0, 0, 255)
    occ, free = classify_pixels(img)
    assert free.tolist() == [[True, False, False]]
    assert occ.tolist() == [[False, False, True]]


def test_yaml_parsing_without_pyyaml(monkeypatch: pytest.MonkeyPatch) -> None:
    real_import = builtins.__import__

    def no_yaml(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "yaml":
            raise ImportError("no yaml")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_yaml)
    text = (
        "# saved by map_saver\nimage: 'office map.png'   # quoted\nmode: raw\n"
        "resolution: 0.025\norigin: [-10.5, -7.25, 0.0]\nnegate: 1\n"
        "occupied_thresh: 0.7\nfree_thresh: 0.2\n"
    )
    cfg = parse_map_yaml(text, source="/maps/office.yaml")
    assert cfg.image == Path("/maps/office map.png")
    assert cfg.resolution_m == 0.025
    assert cfg.origin_xy == (-10.5, -7.25)
    assert cfg.negate is True
    assert (cfg.occupied_thresh, cfg.free_thresh, cfg.mode) == (0.7, 0.2, "raw")
    with pytest.raises(FileFormatError, match="not a flat 'key: value' entry"):
        parse_map_yaml("image: a.png\nnested:\n  key: 1\n", source="m.yaml")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("resolution: 0.05\norigin: [0, 0, 0]\n", "missing required key 'image'"),
        ("image: a.png\norigin: [0, 0, 0]\n", "missing required key 'resolution'"),
        ("image: a.png\nresolution: -1\norigin: [0, 0, 0]\n", "resolution must be > 0"),
        ("image: a.png\nresolution: 0.05\norigin: 3\n", r"origin must be a list \[x, y, yaw\]"),
        ("image: a.png\nresolution: 0.05\norigin: [0, 0]\nnegate: 2\n", "negate must be 0 or 1"),
        (
            "image: a.png\nresolution: 0.05\norigin: [0, 0]\nfree_thresh: 0.9\n",
            "need 0 <= free_thresh <= occupied_thresh",
        ),
        ("image: a.png\nresolution: 0.05\norigin: [0, 0]\nmode: fuzzy\n", "mode must be one of"),
        ("image: a.png\nresolution: [\n", "bad.yaml"),
    ],
)
def test_yaml_errors_name_the_file(text: str, match: str) -> None:
    with pytest.raises(FileFormatError, match=match):
        parse_map_yaml(text, source="bad.yaml")


def test_load_errors(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="no such map file"):
        load_occupancy_map(tmp_path / "none.yaml")
    y = tmp_path / "m.yaml"
    y.write_text(YAML.format(image="missing.pgm", negate=0), encoding="utf-8")
    with pytest.raises(FileFormatError, match=r"missing\.pgm: no such map image"):
        load_occupancy_map(y)
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not a png")
    with pytest.raises(FileFormatError, match=r"junk\.png: not a readable image"):
        load_occupancy_map(junk)
    with pytest.raises(FileFormatError, match=r"unsupported map file type '\.txt'"):
        load_occupancy_map(tmp_path / "map.txt")
    with pytest.raises(InputError, match="applies to bare images"):
        load_occupancy_map(y, resolution_m=0.1)


def test_bare_image_rule(tmp_path: Path) -> None:
    img = np.array([[249, 250, 255], [0, 89, 90]], dtype=np.uint8)
    cv2.imwrite(str(tmp_path / "m.png"), img)
    grid = load_occupancy_map(tmp_path / "m.png")
    assert grid.spec.resolution_m == 0.05
    assert grid.spec.origin_xy == (0.0, 0.0)
    # Flipped: image row 0 is strive row 1.
    assert grid.free.tolist() == [[False, False, False], [False, True, True]]
    assert grid.occupied.tolist() == [[True, True, False], [False, False, False]]
    grid2 = load_occupancy_map(tmp_path / "m.png", resolution_m=0.1)
    assert grid2.spec.resolution_m == 0.1


def test_label_png_round_trip_in_image_orientation(tmp_path: Path) -> None:
    labels = np.array([[0, 1, 2], [300, 65535, 0]], dtype=np.int32)
    save_label_png(tmp_path / "l.png", labels)
    back = cv2.imread(str(tmp_path / "l.png"), cv2.IMREAD_UNCHANGED)
    assert back.dtype == np.uint16
    np.testing.assert_array_equal(back, labels[::-1])
    save_label_png(tmp_path / "l2.png", labels, flip=False)
    np.testing.assert_array_equal(
        cv2.imread(str(tmp_path / "l2.png"), cv2.IMREAD_UNCHANGED), labels
    )
    with pytest.raises(InputError, match=r"labels must lie in \[0, 65535\]"):
        save_label_png(tmp_path / "l3.png", labels + 1)


def test_overlay(tmp_path: Path) -> None:
    y = _write(tmp_path, _image(), YAML.format(image="map.pgm", negate=0))
    grid = load_occupancy_map(y)
    labels = np.zeros(grid.spec.shape, dtype=np.int32)
    labels[0, :3] = 1
    pic = render_overlay(grid, labels)
    assert pic.shape == (3, 4, 3)
    assert pic.dtype == np.uint8
    assert (pic[0] == 0).all()  # occupied top row is black
    assert (pic[1] == 205).all()  # unknown grey
    assert not (pic[2, 0] == 255).all()  # tinted room cell


def test_overlay_colours_follow_label_and_cell_state() -> None:
    # Row 0 (the top of the picture is the largest y) occupied; rows 1-2: rooms 1 and 2 on free
    # cells, then one unknown column. Room cell = 0.45 * grey + 0.55 * palette colour (BGR),
    # room border (a cell whose left or lower neighbour is another room) = 0.5 * palette.
    occ = np.zeros((3, 5), bool)
    occ[0, :] = True
    free = np.zeros((3, 5), bool)
    free[1:, :4] = True
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.05, shape=(3, 5))
    grid = OccupancyGrid(occupied=occ, free=free, unknown=~(occ | free), spec=spec)
    labels = np.zeros((3, 5), np.int32)
    labels[1:, :2] = 1
    labels[1:, 2:4] = 2
    pic = render_overlay(grid, labels)[::-1]  # back to strive rows
    room1, border2, room2, unknown = [247, 195, 174], [54, 121, 93], [174, 247, 217], [205] * 3
    assert pic[0].tolist() == [[0, 0, 0]] * 5
    assert pic[1].tolist() == pic[2].tolist() == [room1, room1, border2, room2, unknown]
    # Labels <= 0 are not rooms; the picture does not depend on the label dtype.
    assert np.array_equal(
        render_overlay(grid, np.where(labels, labels, -1)),
        render_overlay(grid, np.where(labels, labels, 0).astype(np.int64)),
    )
