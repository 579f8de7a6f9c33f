/* Test-only stand-in for Windows' bcryptprimitives.dll, which Wine 8.0 (Debian 12) lacks and
 * every Windows 10 and 11 has: Rust's standard library imports its ProcessPrng for random
 * numbers (hash-map seeds). tests/python/test_platforms.py builds this next to the Windows
 * master it runs under wine; it is never put into an FMU (a test checks that too). */
#include <windows.h>

/* RtlGenRandom, exported by advapi32 under this name. */
BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x10000000 ? 0x10000000 : (ULONG)length;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
