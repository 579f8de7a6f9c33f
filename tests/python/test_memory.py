"""Memory over many life cycles, through the C ABI with ctypes (no fmpy in between): repeated
instantiate/step/free in one loaded library, and repeated load/unload of the library itself, as
fmpy's freeInstance does after every simulate_fmu. The library keeps no global state, so both
must run without growing the resident set."""
import _ctypes
import ctypes
import pathlib
import tempfile
import zipfile
from ctypes import CFUNCTYPE, POINTER, Structure, c_char_p, c_double, c_int, c_size_t, c_void_p

from fmpy import read_model_description

LOGGER = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)
ALLOCATE = CFUNCTYPE(c_void_p, c_size_t, c_size_t)
FREE = CFUNCTYPE(None, c_void_p)
LIBC = ctypes.CDLL(None)
LIBC.calloc.restype, LIBC.calloc.argtypes = c_void_p, [c_size_t, c_size_t]
LIBC.free.argtypes = [c_void_p]


class Callbacks(Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOCATE), ("freeMemory", FREE),
                ("stepFinished", c_void_p), ("componentEnvironment", c_void_p)]


# Kept alive for the whole module: the library may call them at any time.
_logger = LOGGER(lambda *args: None)
_allocate = ALLOCATE(lambda n, size: LIBC.calloc(n, size))
_free = FREE(lambda p: LIBC.free(p))
CALLBACKS = Callbacks(_logger, _allocate, _free, None, None)


def rss_bytes():
    return int(pathlib.Path("/proc/self/statm").read_text().split()[1]) * 4096


def unpacked(fmu: pathlib.Path):
    directory = pathlib.Path(tempfile.mkdtemp(prefix="flexarm-mem-"))
    with zipfile.ZipFile(fmu) as z:
        z.extractall(directory)
    md = read_model_description(str(fmu))
    return directory / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so", md.guid


def open_library(path):
    lib = ctypes.CDLL(str(path))
    lib.fmi2Instantiate.restype = c_void_p
    lib.fmi2Instantiate.argtypes = [c_char_p, c_int, c_char_p, c_char_p, POINTER(Callbacks), c_int, c_int]
    lib.fmi2SetupExperiment.argtypes = [c_void_p, c_int, c_double, c_double, c_int, c_double]
    lib.fmi2EnterInitializationMode.argtypes = [c_void_p]
    lib.fmi2ExitInitializationMode.argtypes = [c_void_p]
    lib.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, c_int]
    lib.fmi2FreeInstance.argtypes = [c_void_p]
    return lib


def life_cycle(lib, guid):
    c = lib.fmi2Instantiate(b"cycle", 1, guid.encode(), b"file:///tmp", ctypes.byref(CALLBACKS), 0, 0)
    assert c, "fmi2Instantiate failed"
    assert lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == 0
    assert lib.fmi2EnterInitializationMode(c) == 0
    assert lib.fmi2ExitInitializationMode(c) in (0, 1)
    assert lib.fmi2DoStep(c, 0.0, 1e-3, 1) == 0
    lib.fmi2FreeInstance(c)


def test_instantiate_step_free_10000_times_without_growth(dist):
    so, guid = unpacked(dist / "FlexArm.fmu")
    lib = open_library(so)
    for _ in range(200):
        life_cycle(lib, guid)
    before = rss_bytes()
    for _ in range(10_000):
        life_cycle(lib, guid)
    growth = rss_bytes() - before
    print(f"RSS {before / 1e6:.2f} MB -> {(before + growth) / 1e6:.2f} MB over 10000 cycles")
    assert growth < 1_000_000, f"RSS grew by {growth} bytes over 10,000 cycles"


def test_load_and_unload_1000_times_without_growth(dist):
    so, guid = unpacked(dist / "HybridCartesianJoint.fmu")
    def load_cycle():
        lib = open_library(so)
        life_cycle(lib, guid)
        handle = lib._handle
        del lib
        _ctypes.dlclose(handle)
    for _ in range(50):
        load_cycle()
    assert so.name not in pathlib.Path("/proc/self/maps").read_text(), "dlclose did not unload the library"
    before = rss_bytes()
    for _ in range(1000):
        load_cycle()
    growth = rss_bytes() - before
    print(f"RSS {before / 1e6:.2f} MB -> {(before + growth) / 1e6:.2f} MB over 1000 load/unload cycles")
    assert growth < 1_000_000, f"RSS grew by {growth} bytes over 1,000 load/unload cycles"
