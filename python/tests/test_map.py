"""Map.build / load / save / query: the answers of `openplace query --json`, from several threads too."""
import json
import logging
import threading

import numpy as np
import pytest

import openplace
from conftest import needs_wordnet

pytestmark = needs_wordnet

INSTRUCTIONS = ["I need to use the toilet", "time to sleep", "I'm feeling hungry", "where can I wash my clothes",
                "I want to watch TV", "where is the hallway"]


@pytest.fixture(scope="module")
def built(building, tmp_path_factory):
    cloud, truth, d = building
    out = tmp_path_factory.mktemp("map") / "m"
    m = openplace.Map.build(d / "scan.ply", out=out, views=3, progress=False)
    return m, out


def test_queries_answer_what_the_cli_prints(built, cli):
    m, out = built
    loaded = openplace.Map.load(out)
    for instruction in INSTRUCTIONS[:3]:
        expected = json.loads(cli("query", out, instruction, "--json").stdout)
        assert m.query(instruction) == expected
        assert loaded.query(instruction) == expected
    expected = json.loads(cli("query", out, "time to sleep", "--json", "--method", "raps", "--coverage", "all",
                              "--alpha", "0.2").stdout)
    assert m.query("time to sleep", method="raps", coverage="all", alpha=0.2) == expected


def test_the_map_directory_is_the_one_the_cli_writes(built, building, cli, tmp_path):
    m, out = built
    _, _, d = building
    cli("build", d / "scan.ply", "--out", tmp_path / "cli", "--views", "3", "--quiet")
    ours = json.loads((out / "map.json").read_text())
    theirs = json.loads((tmp_path / "cli" / "map.json").read_text())
    assert ours["rooms"] == theirs["rooms"]
    assert (out / "embeddings.bin").read_bytes() == (tmp_path / "cli" / "embeddings.bin").read_bytes()


def test_rooms_carry_types_evidence_and_goals(built):
    m, _ = built
    rooms = m.rooms
    assert m.typing == "views+shape" and m.encoder.startswith("lexical/")
    assert len(rooms) >= 4
    for r in rooms:
        assert abs(sum(r["type_probabilities"].values()) - 1) < 1e-6
        assert set(r["evidence"]) <= {"shape", "views"} and "shape" in r["evidence"]
        assert r["polygon"].shape[1] == 2 and r["area_m2"] > 0
        assert r["type"] == max(r["type_probabilities"], key=r["type_probabilities"].get)


def test_a_map_built_in_memory_saves_and_loads(building, built, tmp_path):
    _, _, d = building
    m, _ = built
    mem = openplace.Map.build(d / "scan.ply", views=3, progress=False)
    assert mem.dir is None
    mem.save(tmp_path / "saved")
    again = openplace.Map.load(tmp_path / "saved")
    for instruction in INSTRUCTIONS[:2]:
        a, b = mem.query(instruction), again.query(instruction)
        # map.json stores rounded numbers (polygon vertices among them, which the shape features read): the
        # scores of the saved map differ in the 5th digit at most
        assert [r["id"] for r in a["rooms"]] == [r["id"] for r in b["rooms"]]
        assert [s["score"] for s in a["all_scores"]] == pytest.approx([s["score"] for s in b["all_scores"]], abs=1e-4)
        assert [r["id"] for r in a["rooms"]] == [r["id"] for r in m.query(instruction)["rooms"]]


def test_two_threads_query_at_once(built):
    m, _ = built
    expected = {i: m.query(i) for i in INSTRUCTIONS}
    answers, errors = [], []

    def worker(order):
        try:
            for _ in range(5):
                for i in order:
                    answers.append((i, m.query(i)))
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=worker, args=(INSTRUCTIONS,)),
               threading.Thread(target=worker, args=(INSTRUCTIONS[::-1],))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert len(answers) == 2 * 5 * len(INSTRUCTIONS)
    for i, a in answers:
        assert a == expected[i]


def test_query_options_and_errors(built):
    m, _ = built
    assert m.query("time to sleep", alpha=0.1)["alpha"] == pytest.approx(0.1)
    assert m.query("time to sleep", coverage="all")["coverage"] == "all"
    assert m.query("time to sleep", method="top1")["set_size"] == 1
    # The shipped calibration's thresholds are at 90 % confidence, and the answer says what they rest on.
    r = m.query("time to sleep")
    assert r["confidence"] == pytest.approx(0.9)
    assert r["calibration_instructions"] > 100 and r["calibration_buildings"] > 10
    assert "%d instructions in %d buildings" % (r["calibration_instructions"], r["calibration_buildings"]) in \
        r["guarantee"].replace(",", "")
    plain, sure = m.query("time to sleep", confidence=0), m.query("time to sleep", confidence=0.99)
    assert plain["confidence"] == 0 and sure["confidence"] == pytest.approx(0.99)
    assert plain["q_hat"] <= r["q_hat"] <= sure["q_hat"]
    with pytest.raises(ValueError, match="confidence"):
        m.query("time to sleep", confidence=0.3)
    assert "alpha" in m.query("time to sleep", alpha="best")
    with pytest.raises(ValueError, match="method"):
        m.query("time to sleep", method="best")
    with pytest.raises(ValueError, match="alpha"):
        m.query("time to sleep", alpha=1.5)
    with pytest.raises(ValueError, match="empty"):
        m.query("   ")
    with pytest.raises(TypeError, match="ambiguous"):
        openplace.Map.build("unused.ply", seed=3)  # kmeans.seed and segment.floors.seed
    with pytest.raises(FileNotFoundError, match="no_map_here"):
        openplace.Map.load("no_map_here")


def test_an_unlabelled_cloud_is_typed_by_shape_and_says_so(building, caplog):
    cloud, _, _ = building
    bare = openplace.Cloud.from_numpy(cloud.xyz, rgb=cloud.rgb)
    with caplog.at_level(logging.WARNING, logger="openplace"):
        m = openplace.Map.build(bare, views=3, progress=False)
    assert m.typing == "shape"
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert sum("model fetch" in w for w in warnings) == 1, warnings
    scores = [s["score"] for s in m.query("where is the hallway")["all_scores"]]
    assert max(scores) - min(scores) > 0.01, "shape evidence makes the scores differ"
    assert len(cloud.label) == len(cloud), "the given cloud is not changed"
