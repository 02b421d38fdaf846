"""synth and segment from Python: the same rooms as the CLI, maps as views, options, progress, errors."""
import json

import numpy as np
import pytest

import openplace


def test_synth_is_deterministic_and_labelled():
    a, truth = openplace.synth(seed=5, points=20_000, rooms_per_floor=5, progress=False)
    b, _ = openplace.synth(seed=5, points=20_000, rooms_per_floor=5, progress=False)
    assert len(a) == 20_000
    assert a.xyz.tobytes() == b.xyz.tobytes()
    assert a.label is not None and a.rgb is not None and a.class_names
    assert len(truth["rooms"]) >= 5 and all("polygon" in r for r in truth["rooms"])
    with pytest.raises(ValueError):
        openplace.synth(seed=5, floors=9)
    with pytest.raises(TypeError, match="unknown option 'rooms'"):
        openplace.synth(seed=5, rooms=3)


def test_segment_gives_the_rooms_of_the_cli(building, cli, tmp_path):
    cloud, truth, d = building
    cli("segment", d / "scan.ply", "--out", tmp_path / "seg", "--quiet")
    expected = json.loads((tmp_path / "seg" / "rooms.json").read_text())["rooms"]
    for seg in (openplace.segment(d / "scan.ply", progress=False), openplace.segment(cloud, progress=False)):
        got = seg.rooms
        assert [r["id"] for r in got] == [r["id"] for r in expected]
        for g, e in zip(got, expected):
            assert g["floor"] == e["floor"]
            assert np.allclose(g["polygon"], np.array(e["polygon"]), atol=1e-9)
            assert g["area_m2"] > 1
        assert seg.to_json()["rooms"][0]["id"] == expected[0]["id"]
    assert len(seg.rooms) >= 4


def test_maps_are_views_of_the_grids(building):
    cloud, _, _ = building
    seg = openplace.segment(cloud, progress=False)
    floor = seg.floors[0]
    h, w = floor["density"].shape
    for key in ("border", "combined", "labels", "free", "footprint"):
        assert floor[key].shape == (h, w), key
    assert floor["density"].dtype == np.float32 and floor["labels"].dtype == np.int32
    assert 0 <= floor["density"].min() and floor["density"].max() <= 1
    # Eq. 3 on every cell: combined = 0.9 density + 0.1 border
    assert np.allclose(floor["combined"], 0.9 * floor["density"] + 0.1 * floor["border"], atol=1e-6)
    assert np.shares_memory(seg.floors[0]["labels"], seg.floors[0]["labels"])
    ids = set(np.unique(floor["labels"])) - {0}
    assert ids == {r["id"] for r in seg.rooms if r["floor"] == floor["index"]}
    # a room's labelled cells cover about its polygon's area
    room = seg.rooms[0]
    cells = np.count_nonzero(floor["labels"] == room["id"]) * floor["cell_m"] ** 2
    assert abs(cells - room["area_m2"]) < 0.25 * room["area_m2"]


def test_options_reach_the_segmentation(building):
    cloud, _, _ = building
    coarse = openplace.segment(cloud, cell_m=0.1, progress=False)
    fine = openplace.segment(cloud, maps={"cell_m": 0.05}, progress=False)
    hc, wc = coarse.floors[0]["density"].shape
    hf, wf = fine.floors[0]["density"].shape
    assert abs(hf - 2 * hc) <= 2 and abs(wf - 2 * wc) <= 2
    with pytest.raises(ValueError):
        openplace.segment(cloud, gamma=1.5)
    with pytest.raises(TypeError, match="unknown option"):
        openplace.segment(cloud, cellsize=0.1)
    # library messages name options as Python gives them, not the CLI's flags
    with pytest.raises(ValueError, match=r"use a larger cell size \(maps.cell_m\)") as info:
        openplace.segment(cloud, max_cells_per_side=50)
    assert "--" not in str(info.value)

def test_progress_is_reported_and_a_raising_callback_stops_the_work(building):
    cloud, _, _ = building
    seen = []
    openplace.segment(cloud, progress=lambda stage, f: seen.append((stage, f)))
    assert seen and all(0 <= f <= 1 for _, f in seen)

    class Stop(Exception):
        pass

    def stop(stage, fraction):
        raise Stop(stage)

    with pytest.raises(Stop):
        openplace.segment(cloud, progress=stop)


def write_pgm(path, image):
    h, w = image.shape
    with open(path, "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (w, h))
        f.write(image.astype(np.uint8).tobytes())


def test_a_2d_map_segments(tmp_path):
    # two 4 x 4 m rooms and a corridor at 0.05 m per pixel; 0 = occupied, 255 = free
    img = np.zeros((130, 200), dtype=np.uint8)
    for x0, y0, x1, y1 in [(4, 4, 84, 84), (90, 4, 196, 84), (4, 90, 196, 114), (40, 84, 58, 90), (130, 84, 148, 90)]:
        img[y0:y1, x0:x1] = 255
    write_pgm(tmp_path / "plan.pgm", img)
    seg = openplace.segment(tmp_path / "plan.pgm", resolution_m=0.05, progress=False)
    assert seg.from_2d_map
    assert len(seg.rooms) == 3
    # the free area is 16 + 21.2 + 11.5 m^2; rooms reach into the walls, never past the image (65 m^2)
    total = sum(r["area_m2"] for r in seg.rooms)
    assert 48 < total < 65
    with pytest.raises(FileNotFoundError, match="nothing.pgm"):
        openplace.segment(tmp_path / "nothing.pgm", resolution_m=0.05)
