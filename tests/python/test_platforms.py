"""Every platform's binary in every FMU: linux64, win64, darwin64 (universal) and aarch64-linux.

- What each library is (machine, slices), what it exports (exactly the FMI 2.0 functions), what it
  needs at run time (only the operating system's own libraries), and for macOS its lowest version.
- The Windows and ARM Linux binaries run: the Rust master (examples/master/s5_master.rs), built for
  Windows and for aarch64 Linux by fmu_build, runs three scenarios under wine and under
  qemu-aarch64, and its CSVs equal the x86_64 Linux run's bit for bit.

The libraries are read with LIEF (ELF, PE and Mach-O in one parser)."""
import os
import pathlib
import shutil
import subprocess
import tomllib
import zipfile

import lief
import pytest

from test_library import FMI2_FUNCTIONS, glibc_version

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "examples" / "scenarios"
PLATFORM_FOLDERS = {"linux64", "win64", "darwin64", "aarch64-linux"}
SUFFIX = {"linux64": ".so", "win64": ".dll", "darwin64": ".dylib", "aarch64-linux": ".so"}

# What a Windows 10/11 installation has in System32: the DLLs Rust's standard library and the
# MinGW-w64 C runtime (msvcrt) import. No libgcc_s_seh, libwinpthread or libstdc++.
WINDOWS_SYSTEM_DLLS = {"kernel32.dll", "ntdll.dll", "msvcrt.dll", "userenv.dll", "ws2_32.dll",
                       "bcryptprimitives.dll", "api-ms-win-core-synch-l1-2-0.dll", "advapi32.dll"}
# What every glibc-based Linux has (libgcc_s ships with glibc's own pthread_cancel support).
LINUX_SYSTEM_LIBRARIES = {"libc.so.6", "libm.so.6", "libdl.so.2", "libpthread.so.0", "librt.so.1",
                          "libgcc_s.so.1", "ld-linux-x86-64.so.2", "ld-linux-aarch64.so.1"}
MACOS_MINIMUM = {lief.MachO.Header.CPU_TYPE.X86_64: (10, 12), lief.MachO.Header.CPU_TYPE.ARM64: (11, 0)}

# Every case of every scenario file (issue 16 names S5-line hybrid, S6-line-midmass
# compensation and S4-impact rho = 1; the others cover every law's baselines too).
# The planar scenarios, whose FMUs ./dev test builds for every platform (a robot's scenarios,
# `robot = …`, run on its URDF build, built for this machine only).
SCENARIO_CASES = [(path.stem, case) for path in sorted(SCENARIOS.glob("*.toml"))
                  for spec in [tomllib.loads(path.read_text())] if "robot" not in spec
                  for case in spec["case"]]


def fmus(dist):
    found = sorted(dist.glob("*.fmu"))
    assert any(p.name == "FlexArm.fmu" for p in found), f"no FlexArm.fmu in {dist}"
    return found


def binaries(path):
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist() if name.startswith("binaries/") and not name.endswith("/")}


def test_every_fmu_and_ssp_holds_all_four_platforms(dist):
    for path in fmus(dist):
        names = set(binaries(path))
        expected = {f"binaries/{folder}/{path.stem}{SUFFIX[folder]}" for folder in PLATFORM_FOLDERS}
        assert names == expected, f"{path.name}: {sorted(names)} (the test-only bcryptprimitives.dll must never be here)"
    ssps = sorted((dist / "ssp").glob("*.ssp"))
    assert ssps, f"no SSP packages in {dist / 'ssp'}"
    for ssp in ssps:
        with zipfile.ZipFile(ssp) as archive:
            inner = [n for n in archive.namelist() if n.endswith(".fmu")]
            assert inner, ssp
            for name in inner:
                # The SSP carries the FMUs just built, byte for byte.
                assert archive.read(name) == (dist / pathlib.Path(name).name).read_bytes(), (ssp.name, name)


def parsed(data):
    binary = lief.parse(list(data))
    assert binary is not None, "LIEF cannot parse it"
    return binary


def test_linux_libraries_export_the_fmi2_functions_and_need_only_glibc_2_17(dist):
    machines = {"linux64": lief.ELF.ARCH.X86_64, "aarch64-linux": lief.ELF.ARCH.AARCH64}
    for path in fmus(dist):
        for name, data in binaries(path).items():
            folder = name.split("/")[1]
            if folder not in machines:
                continue
            elf = parsed(data)
            assert elf.header.machine_type == machines[folder], (path.name, name)
            exported = {s.name for s in elf.exported_symbols}
            assert exported == FMI2_FUNCTIONS, (name, sorted(exported ^ FMI2_FUNCTIONS))
            assert set(elf.libraries) <= LINUX_SYSTEM_LIBRARIES, (name, elf.libraries)
            glibc = {v.name for req in elf.symbols_version_requirement for v in req.get_auxiliary_symbols() if v.name.startswith("GLIBC_")}
            assert glibc, f"{name}: no GLIBC version needs read"
            if folder == "aarch64-linux":
                # aarch64's glibc starts at 2.17; the build pins that floor.
                assert max(glibc, key=glibc_version) == "GLIBC_2.17", (name, sorted(glibc))


def test_windows_library_exports_the_fmi2_functions_and_imports_only_system_dlls(dist):
    for path in fmus(dist):
        pe = parsed(binaries(path)[f"binaries/win64/{path.stem}.dll"])
        assert pe.header.machine == lief.PE.Header.MACHINE_TYPES.AMD64, path.name
        exported = {e.name for e in pe.get_export().entries}
        assert exported == FMI2_FUNCTIONS, (path.name, sorted(exported ^ FMI2_FUNCTIONS))
        imported = {library.name.lower() for library in pe.imports}
        assert imported <= WINDOWS_SYSTEM_DLLS, (path.name, sorted(imported - WINDOWS_SYSTEM_DLLS))
        assert "kernel32.dll" in imported, "the import table was misread"


def test_macos_library_is_universal_exports_the_fmi2_functions_needs_only_libsystem(dist):
    fmi2 = {f"_{f}" for f in FMI2_FUNCTIONS}
    for path in fmus(dist):
        data = binaries(path)[f"binaries/darwin64/{path.stem}.dylib"]
        fat = lief.MachO.parse(list(data))
        assert fat is not None and fat.size == 2, f"{path.name}: not a universal binary of two slices"
        cpus = set()
        for i in range(fat.size):
            slice_ = fat.at(i)
            cpu = slice_.header.cpu_type
            cpus.add(cpu)
            exported = {s.name for s in slice_.exported_symbols}
            assert exported == fmi2, (path.name, cpu, sorted(exported ^ fmi2))
            identity = [c.name for c in slice_.commands if c.command == lief.MachO.LoadCommand.TYPE.ID_DYLIB]
            # The library's own name is its file name, not a path of the machine that built it.
            assert identity == ["libflexarm.dylib"], (path.name, identity)
            needed = {c.name for c in slice_.commands if c.command in (lief.MachO.LoadCommand.TYPE.LOAD_DYLIB, lief.MachO.LoadCommand.TYPE.LOAD_WEAK_DYLIB)}
            assert needed == {"/usr/lib/libSystem.B.dylib"}, (path.name, cpu, needed)
            # LC_BUILD_VERSION, or LC_VERSION_MIN_MACOSX, which linkers write for targets before 10.14.
            assert slice_.has_build_version or slice_.has_version_min, f"{path.name}: no minimum macOS version"
            minimum = slice_.build_version.minos if slice_.has_build_version else slice_.version_min.version
            assert tuple(minimum[:2]) <= MACOS_MINIMUM[cpu], (path.name, cpu, minimum)
            if cpu == lief.MachO.Header.CPU_TYPE.ARM64:
                # Apple silicon loads no unsigned code; the linker signs the slice ad hoc.
                assert slice_.has_code_signature, f"{path.name}: arm64 slice not signed"
        assert cpus == set(MACOS_MINIMUM), (path.name, cpus)


def build_cross_masters():
    """examples/master/s5_master.rs for win64 and aarch64-linux, by fmu_build's toolchains."""
    run = subprocess.run(["cargo", "run", "--release", "-q", "-p", "fmu_build", "--", "--program", "s5_master",
                          "--platforms", "win64,aarch64-linux"], cwd=ROOT, check=True, capture_output=True, text=True)
    programs = dict(line.split(" ", 1) for line in run.stdout.splitlines() if line.strip())
    assert set(programs) == {"win64", "aarch64-linux"}, run.stdout
    return {k: pathlib.Path(v) for k, v in programs.items()}


@pytest.fixture(scope="module")
def masters(tmp_path_factory):
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "flexarm-master"], cwd=ROOT, check=True)
    cross = build_cross_masters()
    # The Windows master next to the stand-in for bcryptprimitives.dll (Wine 8.0 lacks it).
    windows = tmp_path_factory.mktemp("win64")
    shutil.copy(cross["win64"], windows / "s5_master.exe")
    subprocess.run(["x86_64-w64-mingw32-gcc", "-shared", "-O2", "-o", str(windows / "bcryptprimitives.dll"),
                    str(ROOT / "tests" / "platforms" / "bcryptprimitives.c"), "-ladvapi32"], check=True)
    return {"linux64": ROOT / "target" / "release" / "s5_master",
            "win64": windows / "s5_master.exe", "aarch64-linux": cross["aarch64-linux"]}


def wine_environment():
    prefix = ROOT / "target" / "wine-prefix"
    prefix.mkdir(parents=True, exist_ok=True)
    # No Mono or Gecko install dialogs, no debug chatter.
    return {**os.environ, "WINEPREFIX": str(prefix), "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree,mshtml="}


def arm_dist(dist, out):
    """The FMUs as an ARM Linux user of fmpy or the fmi crate loads them: both look in
    binaries/linux64 on any 64-bit Linux, so the aarch64-linux binary is put there."""
    out.mkdir(exist_ok=True)
    for path in fmus(dist):
        with zipfile.ZipFile(path) as source, zipfile.ZipFile(out / path.name, "w", zipfile.ZIP_DEFLATED) as target:
            arm = source.read(f"binaries/aarch64-linux/{path.stem}.so")
            for item in source.infolist():
                data = arm if item.filename == f"binaries/linux64/{path.stem}.so" else source.read(item)
                target.writestr(item, data)
    return out


def run_master(platform, program, scenario, case, dist, csv):
    args = [str(SCENARIOS / f"{scenario}.toml"), case, "--dist", str(dist), "--csv", str(csv), "--all-outputs", "--exact"]
    env = None
    if platform == "win64":
        command = ["wine", str(program)]
        env = wine_environment()
    elif platform == "aarch64-linux":
        command = ["qemu-aarch64", "-L", "/usr/aarch64-linux-gnu", str(program)]
    else:
        command = [str(program)]
    result = subprocess.run(command + args, cwd=ROOT, capture_output=True, text=True, env=env, timeout=900)
    assert result.returncode == 0, f"{platform} master failed ({result.returncode}):\n{result.stdout}\n{result.stderr}"
    return csv.read_text()


@pytest.mark.parametrize("scenario, case", SCENARIO_CASES)
def test_windows_and_arm_linux_runs_equal_the_linux_run_bit_for_bit(dist, masters, tmp_path, scenario, case):
    reference = run_master("linux64", masters["linux64"], scenario, case, dist, tmp_path / "linux64.csv")
    rows = reference.splitlines()
    assert len(rows) > 1000 and len(rows[0].split(",")) > 20, "a whole run with every output recorded"
    for platform, platform_dist in [("win64", dist), ("aarch64-linux", arm_dist(dist, tmp_path / "arm-dist"))]:
        text = run_master(platform, masters[platform], scenario, case, platform_dist, tmp_path / f"{platform}.csv")
        if text != reference:
            other = text.splitlines()
            first = next(i for i, (a, b) in enumerate(zip(rows, other)) if a != b) if len(other) == len(rows) else None
            pytest.fail(f"{platform} differs from linux64 ({len(other)} rows against {len(rows)}); first differing row {first}:\n"
                        f"{rows[first] if first is not None else ''}\n{other[first] if first is not None else ''}")
