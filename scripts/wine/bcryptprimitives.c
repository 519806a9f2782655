/* A stand-in for Windows' bcryptprimitives.dll, for the Wine prefix of the test suite only.
 *
 * Rust's standard library on Windows 10+ draws its random seeds (HashMap keys) from
 * bcryptprimitives.dll!ProcessPrng, which every Windows since 10 ships but Debian's Wine 8
 * does not, so every Rust program stops at start-up under that Wine. This DLL provides
 * ProcessPrng on top of advapi32's RtlGenRandom (SystemFunction036). It is never shipped in an
 * FMU: real Windows has the system DLL. Built by scripts/wine/run.sh with x86_64-w64-mingw32-gcc.
 */
#include <windows.h>

/* RtlGenRandom is exported by advapi32 under this name. */
BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length)
{
    /* RtlGenRandom takes a ULONG length: fill large requests in chunks. */
    while (length > 0) {
        ULONG chunk = length > 0x40000000u ? 0x40000000u : (ULONG)length;
        if (!SystemFunction036(data, chunk))
            return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
