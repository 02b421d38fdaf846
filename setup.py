"""Builds the extension module openplace._openplace with the project's CMake (pyproject.toml's backend).

The package is python/openplace; the shipped data (calibrations, the room-shape prior, the instruction
bank) goes into the package as openplace/data, which the package points OPENPLACE_DATA_DIR at.
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        package_dir = Path(self.get_ext_fullpath(ext.name)).resolve().parent
        build_dir = Path(self.build_temp).resolve() / "cmake"
        subprocess.check_call([
            "cmake", "-S", str(ROOT), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release", "-DOPENPLACE_PYTHON=ON",
            "-DOPENPLACE_BUILD_TESTS=OFF", "-DOPENPLACE_BUILD_BENCH=OFF", "-DOPENPLACE_BUILD_FUZZ=OFF",
            "-DPython3_EXECUTABLE=" + sys.executable, "-DOPENPLACE_PYTHON_OUTPUT_DIR=" + str(package_dir)])
        subprocess.check_call(["cmake", "--build", str(build_dir), "--target", "_openplace",
                               "-j", str(os.cpu_count() or 2)])
        data = package_dir / "data"
        shutil.rmtree(data, ignore_errors=True)
        shutil.copytree(ROOT / "data", data)


setup(
    packages=["openplace"],
    package_dir={"": "python"},
    package_data={"openplace": ["__init__.pyi", "py.typed"]},
    ext_modules=[Extension("openplace._openplace", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
