"""Fixtures of the Python tests: the CLI to compare with, WordNet, a small synthetic building."""
import os
import subprocess

import pytest

import openplace

WORDNET = os.environ.get("OPENPLACE_WORDNET_DIR", "/usr/share/wordnet")


def have_wordnet():
    return os.path.exists(os.path.join(WORDNET, "data.noun"))


needs_wordnet = pytest.mark.skipif(not have_wordnet(), reason="no WordNet (Debian: wordnet-base)")


@pytest.fixture(scope="session")
def cli():
    """Runs the openplace command (the one this build made) and returns its stdout; fails on a non-zero exit."""
    binary = os.environ.get("OPENPLACE_BINARY", "openplace")

    def run(*args, check=True):
        r = subprocess.run([binary, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if check and r.returncode != 0:
            raise AssertionError("openplace %s: exit %d\n%s" % (" ".join(map(str, args)), r.returncode, r.stderr))
        return r

    return run


@pytest.fixture(scope="session")
def building(tmp_path_factory):
    """A small labelled synthetic building (seed 3, 6 rooms, 150k points) and its truth, in memory and on disk."""
    cloud, truth = openplace.synth(seed=3, points=150_000, rooms_per_floor=6, progress=False)
    d = tmp_path_factory.mktemp("building")
    cloud.write_ply(d / "scan.ply")
    return cloud, truth, d
