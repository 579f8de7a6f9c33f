"""Shared fixtures: where the built FMUs are, and a low-level loader that captures log messages."""
import os
import pathlib
import shutil
import subprocess
import tempfile
from ctypes import byref

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    calloc,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    free,
)
from fmpy.logging import addLoggerProxy

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def dist() -> pathlib.Path:
    """Directory holding the built .fmu files (FLEXARM_DIST, or built here into dist/)."""
    path = os.environ.get("FLEXARM_DIST")
    if path:
        return pathlib.Path(path)
    subprocess.run(["cargo", "run", "--release", "-q", "-p", "fmu_build", "--", "--out", "dist"], cwd=ROOT, check=True)
    subprocess.run(["cargo", "run", "--release", "-q", "-p", "fmu_build", "--", "--out", "dist/joints7", "--joints", "7"], cwd=ROOT, check=True)
    subprocess.run(["cargo", "run", "--release", "-q", "-p", "fmu_build", "--", "--out", "dist/joints4", "--joints", "4"], cwd=ROOT, check=True)
    return ROOT / "dist"


# The URDF-built FMUs of tests/python/test_spatial.py: (URDF under example-robot-data's robots
# directory, or the project's own; tip link; robot file).
URDF_ROBOTS = {
    "panda": ("robot-data", "panda_description/urdf/panda.urdf", "panda_hand", "examples/robots/panda.toml"),
    "xarm7": ("robot-data", "xarm_description/urdf/xarm7.urdf", "link7", None),
    "arm4": ("project", "examples/robots/arm4.urdf", "tool0", "examples/robots/arm4.toml"),
    "arm7": ("project", "examples/robots/arm7.urdf", "tool0", "examples/robots/arm7.toml"),
    "arm4s6": ("project", "examples/robots/arm4s6.urdf", "tool0", "examples/robots/arm4s6.toml"),
    "panda_like": ("project", "examples/robots/panda_like.urdf", "tool0", "examples/robots/panda_like.toml"),
}


def robot_folder(dist: pathlib.Path, name: str) -> pathlib.Path:
    """The folder of one URDF-built robot's FMUs: <dist>/<name> (./dev test builds it; without
    FLEXARM_DIST it is built here)."""
    import pinocchio_oracle

    where, urdf, tip, robot_file = URDF_ROBOTS[name]
    folder = dist / name
    if not os.environ.get("FLEXARM_DIST"):
        path = pinocchio_oracle.robot_data_dir() / urdf if where == "robot-data" else ROOT / urdf
        command = ["cargo", "run", "--release", "-q", "-p", "fmu_build", "--", "--urdf", str(path), "--tip", tip, "--out", str(folder)]
        subprocess.run(command + (["--robot", str(ROOT / robot_file)] if robot_file else []), cwd=ROOT, check=True)
    assert (folder / "FlexArm.fmu").is_file(), f"{folder} lacks FlexArm.fmu (./dev test builds it)"
    return folder


@pytest.fixture(scope="session")
def robots(dist) -> dict[str, pathlib.Path]:
    """The folder of each URDF-built robot's FMUs ([`robot_folder`])."""
    return {name: robot_folder(dist, name) for name in URDF_ROBOTS}


class Loaded:
    """An extracted FMU with its model description, a value-reference map and captured log."""

    def __init__(self, fmu_path: pathlib.Path):
        self.path = fmu_path
        self.description = read_model_description(str(fmu_path))
        self.unzipdir = extract(str(fmu_path), tempfile.mkdtemp(prefix="flexarm-"))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.messages: list[tuple[int, str, str]] = []

        def log(_component, _instance, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        # Keep references: ctypes callbacks must outlive the instance.
        self._log = log
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))

    def slave(self, name: str = "instance") -> FMU2Slave:
        fmu = FMU2Slave(
            guid=self.description.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.description.coSimulation.modelIdentifier,
            instanceName=name,
        )
        fmu.instantiate(callbacks=self.callbacks)
        return fmu

    def log_text(self) -> str:
        return "\n".join(m for _, _, m in self.messages)

    def cleanup(self):
        shutil.rmtree(self.unzipdir, ignore_errors=True)


@pytest.fixture
def load():
    loaded: list[Loaded] = []

    def _load(path) -> Loaded:
        item = Loaded(pathlib.Path(path))
        loaded.append(item)
        return item

    yield _load
    for item in loaded:
        item.cleanup()
