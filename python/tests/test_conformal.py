"""openplace.conformal: the sets of `openplace conformal` on the same scores, coverage on exchangeable data."""
import json

import numpy as np
import pytest

import openplace


def draw(n, rooms, seed):
    """Softmax scores of N(0, 1.5) logits, the right room drawn from the scores (exchangeable samples)."""
    rng = np.random.default_rng(seed)
    logits = rng.normal(0, 1.5, size=(n, rooms))
    p = np.exp(logits)
    p /= p.sum(axis=1, keepdims=True)
    truth = np.array([rng.choice(rooms, p=row) for row in p])
    return p, truth


def write_lines(path, scores, truth=None):
    with open(path, "w") as f:
        for i, row in enumerate(scores):
            line = {"scores": [float(v) for v in row]}
            if truth is not None:
                line["truth"] = [int(truth[i])]
            f.write(json.dumps(line) + "\n")


@pytest.mark.parametrize("method,extra,cli_extra", [
    ("acp", {}, []),
    ("acp", {"randomized": True, "seed": 4}, ["--randomized", "--seed", "4"]),
    ("acp", {"sets": "tight"}, ["--tight"]),
    ("raps", {"sets": "tight", "lam": 0.05, "k_reg": 2}, ["--tight", "--lambda", "0.05", "--k-reg", "2"]),
    ("raps", {"lam": 0.05, "k_reg": 2}, ["--lambda", "0.05", "--k-reg", "2"]),
    ("cp", {}, []),
    ("top1", {}, []),
])
def test_sets_equal_the_cli(tmp_path, cli, method, extra, cli_extra):
    cal, cal_truth = draw(300, 8, seed=1)
    test, test_truth = draw(50, 8, seed=2)
    write_lines(tmp_path / "cal.jsonl", cal, cal_truth)
    write_lines(tmp_path / "test.jsonl", test, test_truth)
    out = cli("conformal", "--calibration-scores", tmp_path / "cal.jsonl", "--test-scores", tmp_path / "test.jsonl",
              "--alpha", "0.1", "--method", method, *cli_extra).stdout.splitlines()
    lines = [json.loads(l) for l in out]
    summary = lines[-1]["summary"]
    got = openplace.conformal(cal, cal_truth, test, 0.1, method=method, test_truth=test_truth, **extra)
    assert got["sets"] == [l["set"] for l in lines[:-1]]
    assert got["mean_set_size"] == pytest.approx(summary["mean_set_size"])
    assert got["coverage"] == pytest.approx(summary["coverage"])
    if method != "top1":
        assert got["q_hat"] == pytest.approx(summary["q_hat"])


def test_coverage_holds_on_exchangeable_samples():
    for seed in range(5):
        scores, truth = draw(4000, 8, seed=10 + seed)
        cal, test = slice(0, 2000), slice(2000, 4000)
        for method, kwargs, exact in [("cp", {}, True), ("acp", {"randomized": True}, True), ("acp", {}, False),
                                      ("acp", {"sets": "tight"}, True)]:
            r = openplace.conformal(scores[cal], truth[cal], scores[test], 0.1, method=method,
                                    test_truth=truth[test], seed=seed, **kwargs)
            assert r["coverage"] >= 0.9 - 0.025, (method, kwargs, r["coverage"])
            if exact:
                assert r["coverage"] <= 0.9 + 0.025, (method, kwargs, r["coverage"])


def test_ragged_lists_and_any_coverage():
    cal = [[0.7, 0.2, 0.1], [0.5, 0.5], [0.1, 0.1, 0.1, 0.7]] * 10
    truth = [[0], [0, 1], [3]] * 10
    r = openplace.conformal(cal, truth, [[0.6, 0.4], [0.25, 0.25, 0.5]], 0.2, coverage="any")
    assert len(r["sets"]) == 2 and all(len(s) >= 1 for s in r["sets"])
    assert r["calibration_samples"] == 30


def test_too_few_samples_give_full_sets_and_bad_scores_are_errors():
    r = openplace.conformal([[0.9, 0.1]] * 5, [0] * 5, [[0.5, 0.3, 0.2]], 0.1)
    assert r["q_hat"] is None and r["sets"] == [[0, 1, 2]]
    with pytest.raises(ValueError, match="calibration sample 1: scores sum to"):
        openplace.conformal([[0.9, 0.1], [0.9, 0.3]], [0, 0], [[1.0]], 0.1)
    with pytest.raises(ValueError, match="truth index 5 out of range"):
        openplace.conformal([[0.9, 0.1]], [5], [[1.0]], 0.1)
    with pytest.raises(ValueError, match="alpha"):
        openplace.conformal([[0.9, 0.1]], [0], [[1.0]], 1.0)
    with pytest.raises(ValueError, match="method"):
        openplace.conformal([[0.9, 0.1]], [0], [[1.0]], 0.1, method="aps")
