"""The linux64 library inside every .fmu (test_platforms.py checks the other platforms'): built for x86_64 Linux, needs no glibc newer than 2.28
(RHEL 8; Ubuntu 20.04 has 2.31), and exports exactly the FMI 2.0 functions.

Reads the ELF itself (dynamic symbol table and .gnu.version_r) so that it needs no binutils."""
import struct
import zipfile

# The oldest glibc the FMUs must load on: RHEL 8.
OLDEST_GLIBC = (2, 28)

# Every function of the FMI 2.0 API (fmi2Functions.h): common, Co-Simulation and Model Exchange.
FMI2_FUNCTIONS = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
    "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
    "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString",
    "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep",
    "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives",
    "fmi2GetEventIndicators", "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates",
}

EM_X86_64 = 62
SHT_DYNSYM = 11
SHT_GNU_VERNEED = 0x6FFFFFFE
SHN_UNDEF = 0
STB_GLOBAL, STB_WEAK = 1, 2
STT_SECTION = 3


class Elf64:
    """The parts of a little-endian ELF64 shared object this test needs."""

    def __init__(self, data: bytes):
        assert data[:4] == b"\x7fELF", "not an ELF file"
        assert data[4] == 2 and data[5] == 1, "not a little-endian 64-bit ELF"
        self.data = data
        self.machine = struct.unpack_from("<H", data, 18)[0]
        shoff, = struct.unpack_from("<Q", data, 0x28)
        shentsize, shnum = struct.unpack_from("<HH", data, 0x3A)
        # (type, offset, size, link, info, entsize) of each section
        self.sections = []
        for i in range(shnum):
            _name, kind, _flags, _addr, offset, size, link, info, _align, entsize = struct.unpack_from(
                "<IIQQQQIIQQ", data, shoff + i * shentsize)
            self.sections.append((kind, offset, size, link, info, entsize))

    def string(self, strtab_index: int, position: int) -> str:
        offset = self.sections[strtab_index][1] + position
        return self.data[offset:self.data.index(b"\0", offset)].decode()

    def section(self, kind: int):
        found = [s for s in self.sections if s[0] == kind]
        assert len(found) == 1, f"{len(found)} sections of type {kind:#x}"
        return found[0]

    def exported_symbols(self) -> set[str]:
        """Defined global or weak symbols of the dynamic symbol table (what `nm -D --defined-only` lists)."""
        _, offset, size, link, _, entsize = self.section(SHT_DYNSYM)
        names = set()
        for position in range(offset, offset + size, entsize):
            name, info, _other, shndx = struct.unpack_from("<IBBH", self.data, position)
            if shndx != SHN_UNDEF and info >> 4 in (STB_GLOBAL, STB_WEAK) and info & 0xF != STT_SECTION:
                names.add(self.string(link, name))
        return names

    def version_needs(self) -> dict[str, set[str]]:
        """The .gnu.version_r section: for each needed library, the symbol versions it must provide."""
        _, offset, _, link, count, _ = self.section(SHT_GNU_VERNEED)
        needs = {}
        for _ in range(count):
            _version, aux_count, file, aux, next_need = struct.unpack_from("<HHIII", self.data, offset)
            versions = needs.setdefault(self.string(link, file), set())
            aux_offset = offset + aux
            for _ in range(aux_count):
                _hash, _flags, _other, name, next_aux = struct.unpack_from("<IHHII", self.data, aux_offset)
                versions.add(self.string(link, name))
                aux_offset += next_aux
            offset += next_need
        return needs


def glibc_version(tag: str) -> tuple[int, ...]:
    return tuple(int(part) for part in tag.removeprefix("GLIBC_").split("."))


def libraries(dist):
    fmus = sorted(dist.glob("*.fmu")) + sorted((dist / "joints7").glob("*.fmu"))
    assert any(p.name == "FlexArm.fmu" for p in fmus), f"no FlexArm.fmu in {dist}"
    for path in fmus:
        with zipfile.ZipFile(path) as archive:
            binaries = [n for n in archive.namelist() if n.startswith("binaries/linux64/")]
            yield path, binaries, (archive.read(binaries[0]) if len(binaries) == 1 else None)


def test_each_fmu_has_one_x86_64_library_under_linux64(dist):
    for path, binaries, data in libraries(dist):
        model_identifier = path.stem
        assert binaries == [f"binaries/linux64/{model_identifier}.so"], f"{path}: {binaries}"
        assert Elf64(data).machine == EM_X86_64, path


def test_library_needs_no_glibc_newer_than_rhel8(dist):
    for path, _, data in libraries(dist):
        needs = Elf64(data).version_needs()
        glibc = {tag for versions in needs.values() for tag in versions if tag.startswith("GLIBC_")}
        # Every x86-64 glibc binary needs the base version: without it the section was misread.
        assert "GLIBC_2.2.5" in glibc, f"{path}: {needs}"
        too_new = sorted((tag for tag in glibc if glibc_version(tag) > OLDEST_GLIBC), key=glibc_version)
        assert not too_new, f"{path} needs {too_new} (all needs: {needs})"


def test_library_exports_exactly_the_fmi2_functions(dist):
    for path, _, data in libraries(dist):
        exported = Elf64(data).exported_symbols()
        assert exported == FMI2_FUNCTIONS, (
            f"{path}: extra {sorted(exported - FMI2_FUNCTIONS)}, missing {sorted(FMI2_FUNCTIONS - exported)}")


def test_glibc_versions_compare_as_numbers():
    # As strings, "2.3" > "2.28" and "2.34" < "2.4".
    assert glibc_version("GLIBC_2.3") < OLDEST_GLIBC < glibc_version("GLIBC_2.34")
    assert glibc_version("GLIBC_2.2.5") < glibc_version("GLIBC_2.14")
