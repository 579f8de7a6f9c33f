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
