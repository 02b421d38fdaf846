"""openplace: rooms from a 3D scan or a 2D map, and the set of rooms that fits what a person asks.

    import openplace
    cloud, truth = openplace.synth(seed=7, points=1_000_000)
    seg = openplace.segment(cloud)                    # floors, maps, room polygons
    m = openplace.Map.build(cloud)                    # rooms typed, views embedded
    m.query("I'm feeling hungry")["rooms"]            # a conformal set of rooms

Every function wraps openplace's C++ libraries (the same code as the `openplace` command); long calls
release the GIL. Options are keyword arguments with the C++ defaults: a field of the options struct
(`cell_m=0.1`), a nested struct as a dict (`maps={"cell_m": 0.1}`), or a field of a nested struct by its
name when only one struct has it. Bad options and bad input raise ValueError, files that cannot be read
FileNotFoundError or OSError, with the library's messages. The library's warnings go to the
"openplace" logger (printed to stderr unless logging is configured otherwise).

See docs/PYTHON.md.
"""
from __future__ import annotations

import json
import os
import sys
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

# A pip-installed package carries the shipped data (calibrations, the room-shape prior) beside it.
_PACKAGE_DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
if os.path.isdir(_PACKAGE_DATA) and not os.environ.get("OPENPLACE_DATA_DIR"):
    os.environ["OPENPLACE_DATA_DIR"] = _PACKAGE_DATA

from . import _openplace as _core  # noqa: E402
from ._openplace import (BuildOptions, CameraPlacementOptions, Cloud, FloorPlanOptions,  # noqa: E402
                         FloorSplitOptions, GeometricDetectorOptions, KMeansOptions, MapOptions, RenderOptions,
                         SamplingOptions, SegmentOptions, Segmentation, SensorFrameOptions, SnapOptions,
                         SynthOptions, read_cloud)

__version__ = _core.__version__
__all__ = ["Cloud", "Segmentation", "Map", "read_cloud", "synth", "segment", "conformal", "configure",
           "BuildOptions", "CameraPlacementOptions", "FloorPlanOptions", "FloorSplitOptions",
           "GeometricDetectorOptions", "KMeansOptions", "MapOptions", "RenderOptions", "SamplingOptions",
           "SegmentOptions", "SensorFrameOptions", "SnapOptions", "SynthOptions"]

PathLike = Union[str, "os.PathLike[str]"]
Progress = Union[None, bool, Callable[[str, float], Any]]


def _is_options(value: Any) -> bool:
    return hasattr(type(value), "_fields")


def _leaf_owners(options: Any, name: str, prefix: str = "") -> List[Tuple[Any, str]]:
    """The nested option structs (with their dotted paths) that have a field `name`."""
    found = []
    for field in type(options)._fields:
        value = getattr(options, field)
        if _is_options(value):
            path = prefix + field
            if name in type(value)._fields:
                found.append((value, path))
            found.extend(_leaf_owners(value, name, path + "."))
    return found


def configure(options: Any, where: str = "options", **kwargs: Any) -> Any:
    """Sets keyword options on an options struct (in place) and validates it with its check().

    A name is a field of `options`, a nested struct given as a dict, or a field of exactly one nested
    struct. Unknown or ambiguous names raise TypeError; values out of range ValueError.
    """
    for name, value in kwargs.items():
        if name in type(options)._fields:
            current = getattr(options, name)
            if _is_options(current) and isinstance(value, dict):
                configure(current, where + "." + name, **value)
            else:
                setattr(options, name, value)
            continue
        owners = _leaf_owners(options, name)
        if len(owners) == 1:
            setattr(owners[0][0], name, value)
        elif not owners:
            raise TypeError("%s: unknown option %r (options: %s)" % (where, name, ", ".join(_all_names(options))))
        else:
            raise TypeError("%s: %r is ambiguous (%s); give it as a dict" %
                            (where, name, ", ".join(p + "." + name for _, p in owners)))
    options.check()
    return options


def _all_names(options: Any, prefix: str = "") -> List[str]:
    names = []
    for field in type(options)._fields:
        value = getattr(options, field)
        if _is_options(value):
            names.extend(_all_names(value, prefix + field + "."))
        else:
            names.append(prefix + field)
    return names


def _progress(progress: Progress) -> Optional[Callable[[str, float], Any]]:
    """None/True: a tqdm bar when tqdm is importable and stderr is a terminal; False: none; a callable: it."""
    if callable(progress):
        return progress
    if progress is False:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    if progress is None and not sys.stderr.isatty():
        return None
    bars: Dict[str, Any] = {}

    def report(stage: str, fraction: float) -> None:
        bar = bars.get(stage)
        if bar is None:
            for old in bars.values():
                old.close()
            bars.clear()
            bar = bars[stage] = tqdm(total=1000, desc=stage, leave=False)
        bar.update(int(round(fraction * 1000)) - bar.n)
        if fraction >= 1:
            bar.close()

    return report


def _frame(up: str, units: str) -> SensorFrameOptions:
    frame = SensorFrameOptions()
    frame.up = up
    frame.units = units
    frame.check()
    return frame


def _input(cloud_or_path: Union[Cloud, PathLike]) -> Union[Cloud, str]:
    return cloud_or_path if isinstance(cloud_or_path, Cloud) else os.fspath(cloud_or_path)


def _cloud_from_open3d(pcd: Any, label: Any = None) -> Cloud:
    """A cloud from an Open3D PointCloud (points, and colours in [0, 1] when it has them)."""
    import numpy as np
    xyz = np.asarray(pcd.points, dtype=np.float32)
    rgb = None
    if pcd.has_colors():
        rgb = np.clip(np.rint(np.asarray(pcd.colors) * 255.0), 0, 255).astype(np.uint8)
    return Cloud.from_numpy(xyz, rgb=rgb, label=label)


Cloud.from_open3d = staticmethod(_cloud_from_open3d)


def synth(seed: int = 1, floors: int = 1, points: Optional[int] = None, layout: Optional[PathLike] = None,
          progress: Progress = None, **options: Any) -> Tuple[Cloud, dict]:
    """A synthetic building: (labelled cloud, ground truth as truth.json holds it).

    `points` scales the scan to exactly that many points (default: 400 per m^2 of surface); `layout`
    builds from a layout file (truth.json, an imported plan) instead of a procedural plan. Other
    options: SynthOptions, FloorPlanOptions (`rooms_per_floor=12`), SamplingOptions (`mode="uniform"`,
    `noise_m=0.01`).
    """
    o = SynthOptions()
    o.seed = seed
    o.plan.floors = floors
    if points is not None:
        o.sampling.target_points = int(points)
    configure(o, "synth", **options)
    return _core._synth(o, None if layout is None else os.fspath(layout), _progress(progress))


def segment(cloud_or_path: Union[Cloud, PathLike], up: str = "auto", units: str = "auto",
            resolution_m: Optional[float] = None, progress: Progress = None, **options: Any) -> Segmentation:
    """Floors and rooms of a cloud, a scan file (.ply, .pcd, .xyz) or a 2D map (.yaml, .png, .pgm).

    A cloud is converted to metres with z up as a file is (`up`, `units`: "auto" detects them); the
    given cloud is not changed. Options: SegmentOptions (`detector_kind="learned"`, `region_model`),
    MapOptions (`cell_m`, `gamma`, ...), FloorSplitOptions, GeometricDetectorOptions (`min_room_area_m2`,
    ...), LearnedDetectorOptions (`fused_boundary`, ...).
    """
    o = configure(SegmentOptions(), "segment", **options)
    return _core._segment(_input(cloud_or_path), o, _frame(up, units), resolution_m, _progress(progress))


def _set_kind(randomized: bool, sets: Optional[str]) -> str:
    """The kind of set for the core: "" leaves the choice to the calibration (conformal(): conservative)."""
    if sets is None:
        return "randomized" if randomized else ""
    if randomized and sets != "randomized":
        raise ValueError("randomized=True and sets=%r disagree; give one of them" % sets)
    return str(sets)


def conformal(cal_scores: Any, cal_truth: Any, test_scores: Any, alpha: float, method: str = "acp",
              coverage: str = "all", randomized: bool = False, seed: int = 1, lam: float = 0.0, k_reg: int = 0,
              test_truth: Any = None, sets: Optional[str] = None) -> dict:
    """Conformal prediction sets on given softmax scores, as `openplace conformal` computes them.

    cal_scores, test_scores: 2D arrays or lists of score lists (each a distribution over candidates;
    samples may differ in length); cal_truth (and test_truth): per sample the right indices, a 1D int
    array (one each) or a list of lists. method: "acp" (Eq. 5-12), "raps" (lam, k_reg), "cp" or "top1";
    coverage: "all" (every right index) or "any" (one); sets: the kind of ACP and RAPS set,
    "conservative" (default), "randomized" (the same as randomized=True) or "tight". Returns a dict: sets (per test sample, in rank
    order), q_hat (None: too few calibration samples for alpha, full sets), mean_set_size, and coverage
    when test_truth is given.
    """
    return _core._conformal(cal_scores, cal_truth, test_scores, float(alpha), method, coverage,
                            _set_kind(randomized, sets), int(seed), float(lam), int(k_reg), test_truth)


class Map:
    """A building map: rooms with their type probabilities and view embeddings, ready for queries.

    Made by Map.build (from a cloud, a scan file or a 2D map) or Map.load (a map directory written by
    `openplace build` or Map.save). Queries use the encoder the map was built with and its
    calibration (the shipped one for how the map was built, or `calibration=`), loaded on the first
    query; a Map answers queries from several threads at once.
    """

    def __init__(self, core: Any):
        self._core = core

    @classmethod
    def build(cls, cloud_or_path: Union[Cloud, PathLike], encoder: str = "lexical", model: Optional[str] = None,
              out: Optional[PathLike] = None, rooms: Optional[PathLike] = None,
              shape_prior: Optional[PathLike] = None, no_shape_prior: bool = False, ignore_labels: bool = False,
              up: str = "auto", units: str = "auto", resolution_m: Optional[float] = None,
              wordnet: Optional[PathLike] = None, progress: Progress = None, **options: Any) -> "Map":
        """Segments (unless `rooms` gives a rooms.json or truth.json), snaps and encodes every room.

        With `out` the map directory is written (atomically) as `openplace build --out` writes it,
        snapshots included; without, the map lives in memory (Map.save writes it later). Options:
        BuildOptions (`aggregation`, `goal_clearance_m`), SegmentOptions and its parts, SnapOptions
        (`views=12`), KMeansOptions (`k=3`).
        """
        o = configure(BuildOptions(), "Map.build", **options)
        core = _core._Map.build(_input(cloud_or_path), o, encoder, model or "", os.fspath(wordnet or ""),
                                os.fspath(out or ""), None if rooms is None else os.fspath(rooms),
                                None if shape_prior is None else os.fspath(shape_prior), no_shape_prior,
                                ignore_labels, _frame(up, units), resolution_m, _progress(progress))
        return cls(core)

    @classmethod
    def load(cls, dir: PathLike, calibration: Optional[PathLike] = None, model: Optional[str] = None,
             wordnet: Optional[PathLike] = None) -> "Map":
        """Reads a map directory. `model` overrides the CLIP model path stored in the map (the weights'
        identity must still match); `calibration` a calibration file instead of the shipped one."""
        return cls(_core._Map.load(os.fspath(dir), None if calibration is None else os.fspath(calibration),
                                   model or "", os.fspath(wordnet or "")))

    def save(self, dir: PathLike) -> None:
        """Writes map.json and embeddings.bin into `dir` (created when missing; each file atomically)."""
        self._core.save(os.fspath(dir))

    @property
    def rooms(self) -> List[dict]:
        """Per room: id, floor, type, polygon ((N, 2) metres), area_m2, type_probabilities (type -> P),
        evidence ("shape", "views"), goal (x, y) and goal_clearance_m."""
        return self._core.rooms()

    @property
    def floors(self) -> List[dict]:
        return self._core.floors

    @property
    def typing(self) -> str:
        """How rooms are typed: "views+shape", "shape", "views" or "none"."""
        return self._core.typing

    @property
    def encoder(self) -> str:
        return self._core.encoder

    @property
    def dir(self) -> Optional[str]:
        return self._core.dir or None

    @property
    def notes(self) -> List[str]:
        return self._core.notes

    def query(self, instruction: str, method: str = "acp", alpha: Union[None, float, str] = None,
              coverage: str = "any", randomized: bool = False, seed: int = 1, sets: Optional[str] = None,
              confidence: Optional[float] = None) -> dict:
        """The set of rooms that fits `instruction`: the dict `openplace query --json` prints.

        method: "acp", "raps", "cp" or "top1"; alpha: the error rate (default: the calibration's
        alpha*, at most 0.3; "best": its unrestricted alpha*); coverage: "any" (a right room) or
        "all" (every right room); sets: the calibration's kind by default (tight in the shipped ones:
        never empty, calibrated with the score their rule tests), "conservative" (the paper's ACP),
        "randomized" (the same as randomized=True) or "tight"; confidence: how sure the guarantee is to hold
        for new instructions and buildings (default: the calibration's, 0.9 in the shipped ones; 0: the plain
        conformal quantile). Keys: instruction, method, coverage, alpha, q_hat, rooms (the set),
        all_scores, set_size, calibration, calibration_samples, calibration_instructions,
        calibration_buildings, confidence (0: the plain conformal quantile), informative, guarantee,
        instruction_types.
        """
        return self._core.query(instruction, method, alpha, coverage, _set_kind(randomized, sets), int(seed),
                                None if confidence is None else float(confidence))

    def __repr__(self) -> str:
        return "<openplace.Map %d rooms, %s, typed from %s>" % (len(self.rooms), self.encoder, self.typing)
