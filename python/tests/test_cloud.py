"""Cloud: NumPy views without copies, round trips through files in both directions, errors."""
import gc
import logging

import numpy as np
import pytest

import openplace


def make_arrays(n=1000, seed=0):
    rng = np.random.default_rng(seed)
    xyz = rng.normal(size=(n, 3)).astype(np.float32) * 5
    rgb = rng.integers(0, 256, size=(n, 3), dtype=np.uint8)
    label = rng.integers(0, 20, size=n, dtype=np.int32)
    return xyz, rgb, label


def test_from_numpy_keeps_every_value():
    xyz, rgb, label = make_arrays()
    cloud = openplace.Cloud.from_numpy(xyz, rgb=rgb, label=label, class_names={3: "bed"})
    assert len(cloud) == 1000
    assert cloud.xyz.dtype == np.float32 and cloud.xyz.shape == (1000, 3)
    assert np.array_equal(cloud.xyz, xyz)
    assert np.array_equal(cloud.rgb, rgb)
    assert np.array_equal(cloud.label, label)
    assert cloud.instance is None
    assert cloud.class_names == {3: "bed"}
    # float64 input is converted, not refused
    assert np.array_equal(openplace.Cloud.from_numpy(xyz.astype(np.float64)).xyz, xyz)


def test_views_do_not_copy_and_keep_the_cloud_alive():
    xyz, rgb, label = make_arrays()
    cloud = openplace.Cloud.from_numpy(xyz, rgb=rgb, label=label)
    a, b = cloud.xyz, cloud.xyz
    assert np.shares_memory(a, b), "two views of one cloud see the same memory"
    assert not np.shares_memory(a, xyz), "from_numpy copies once into the cloud"
    a[0, 0] = 123.5
    assert cloud.xyz[0, 0] == 123.5, "a write through a view reaches the cloud"
    assert a.flags["C_CONTIGUOUS"] and a.strides == (12, 4)
    assert cloud.rgb.strides == (3, 1)
    view = cloud.label
    del cloud, a, b
    gc.collect()
    assert np.array_equal(view, label), "the view keeps the cloud alive"


def write_ply_with_numpy(path, xyz, rgb, label):
    """A binary PLY written by NumPy alone, the layout any PLY writer uses."""
    n = len(xyz)
    header = ("ply\nformat binary_little_endian 1.0\nelement vertex %d\n"
              "property float x\nproperty float y\nproperty float z\n"
              "property uchar red\nproperty uchar green\nproperty uchar blue\n"
              "property int label\nend_header\n" % n).encode()
    rec = np.empty(n, dtype=[("xyz", "<f4", 3), ("rgb", "u1", 3), ("label", "<i4")])
    rec["xyz"], rec["rgb"], rec["label"] = xyz, rgb, label
    with open(path, "wb") as f:
        f.write(header)
        f.write(rec.tobytes())


def test_a_cloud_written_by_python_is_read_by_cpp_bit_for_bit(tmp_path):
    xyz, rgb, label = make_arrays(5000, seed=1)
    write_ply_with_numpy(tmp_path / "np.ply", xyz, rgb, label)
    cloud = openplace.read_cloud(tmp_path / "np.ply")
    assert cloud.xyz.tobytes() == xyz.tobytes()
    assert cloud.rgb.tobytes() == rgb.tobytes()
    assert cloud.label.tobytes() == label.tobytes()


def test_write_ply_then_read_is_identical_and_numpy_reads_it(tmp_path):
    xyz, rgb, label = make_arrays(777, seed=2)
    openplace.Cloud.from_numpy(xyz, rgb=rgb, label=label).write_ply(tmp_path / "c.ply")
    assert not (tmp_path / "c.labels.json").exists(), "no class names, no sidecar"
    back = openplace.read_cloud(tmp_path / "c.ply")
    assert back.xyz.tobytes() == xyz.tobytes() and back.rgb.tobytes() == rgb.tobytes()
    assert back.label.tobytes() == label.tobytes()
    data = (tmp_path / "c.ply").read_bytes()
    body = data[data.index(b"end_header\n") + len(b"end_header\n"):]
    rec = np.frombuffer(body, dtype=[("xyz", "<f4", 3), ("rgb", "u1", 3), ("label", "<i4")])
    assert np.array_equal(rec["xyz"], xyz)


def test_bad_arrays_are_value_errors():
    xyz, rgb, label = make_arrays(10)
    with pytest.raises(ValueError, match=r"xyz must have shape \(N, 3\)"):
        openplace.Cloud.from_numpy(xyz[:, :2])
    with pytest.raises(ValueError, match="rgb has 9 rows, xyz has 10"):
        openplace.Cloud.from_numpy(xyz, rgb=rgb[:9])
    with pytest.raises(ValueError, match=r"label must have shape \(N,\)"):
        openplace.Cloud.from_numpy(xyz, label=label.reshape(5, 2))
    bad = xyz.copy()
    bad[4, 1] = np.nan
    with pytest.raises(ValueError, match="row 4 is not finite"):
        openplace.Cloud.from_numpy(bad)


def test_file_errors_name_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.ply"):
        openplace.read_cloud(tmp_path / "missing.ply")
    (tmp_path / "bad.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\n"
                                       b"property float x\nend_header\n\x00\x00")
    with pytest.raises(OSError, match="bad.ply") as info:
        openplace.read_cloud(tmp_path / "bad.ply")
    assert not isinstance(info.value, FileNotFoundError)


def test_from_open3d():
    o3d = pytest.importorskip("open3d")
    xyz, rgb, _ = make_arrays(300, seed=3)
    pcd = o3d.geometry.PointCloud()
    pcd.points = o3d.utility.Vector3dVector(xyz.astype(np.float64))
    pcd.colors = o3d.utility.Vector3dVector(rgb.astype(np.float64) / 255.0)
    cloud = openplace.Cloud.from_open3d(pcd)
    assert np.array_equal(cloud.xyz, xyz)
    assert np.array_equal(cloud.rgb, rgb)


def test_class_names_travel_in_the_sidecar(tmp_path):
    xyz, rgb, label = make_arrays(50, seed=4)
    names = {int(v): "class%d" % v for v in np.unique(label)}
    openplace.Cloud.from_numpy(xyz, label=label, class_names=names).write_ply(tmp_path / "s.ply")
    assert (tmp_path / "s.labels.json").exists()
    assert openplace.read_cloud(tmp_path / "s.ply").class_names == names
