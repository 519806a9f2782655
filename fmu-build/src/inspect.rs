//! What a packaged FMU binary needs from the machine that loads it, read from the binary itself:
//! the CPU, glibc symbol versions, needed libraries and exported names of a Linux `.so` (its ELF
//! header, `.gnu.version_r` requirements, `DT_NEEDED` entries and dynamic symbols) and the DLLs
//! and exported names of a Windows `.dll` (its PE import and export tables).
//!
//! `fmu-build` refuses to package a binary that fails [`check_linux`] or [`check_windows`], and
//! `fmu-build/tests/binaries.rs` runs the same checks on the archives it wrote.

use object::read::elf::{Dyn, ElfFile64};
use object::{Endianness, Object, ObjectKind};

/// The oldest glibc the Linux binaries (x86_64 and aarch64) support: the manylinux2014 baseline (RHEL/CentOS 7;
/// every maintained enterprise Linux is newer).
pub const GLIBC_BASELINE: (u32, u32) = (2, 17);

/// Every FMI 2.0 function an FMU with Co-Simulation and Model Exchange exports (FMI 2.0.4,
/// `fmi2Functions.h`: the common functions, the functions for FMI states and directional
/// derivatives, the Co-Simulation and the Model-Exchange functions). Importers resolve each by
/// this plain, undecorated name.
pub const FMI2_FUNCTIONS: &[&str] = &[
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
];

/// DLLs that every 64-bit Windows since 10 has in `System32` (lower case). Rust's standard
/// library and mingw's C runtime use these; anything else (`libgcc_s_seh-1.dll`,
/// `libwinpthread-1.dll`, …) would have to be shipped beside the FMU's DLL.
pub const WINDOWS_SYSTEM_DLLS: &[&str] = &[
    "kernel32.dll",
    "ntdll.dll",
    "advapi32.dll",
    "bcrypt.dll",
    "bcryptprimitives.dll",
    "msvcrt.dll",
    "ucrtbase.dll",
    "userenv.dll",
    "ws2_32.dll",
    "shell32.dll",
    "ole32.dll",
    "user32.dll",
    "synchronization.dll",
];

/// The CPU of a Linux FMU binary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinuxArch {
    /// x86-64 (FMI 2.0 `linux64`, FMI 3.0 `x86_64-linux`).
    X86_64,
    /// 64-bit Arm (FMI 3.0 `aarch64-linux`; FMI 2.0 names no folder for it).
    Aarch64,
}

impl LinuxArch {
    /// The ELF header's `e_machine`.
    pub fn e_machine(self) -> u16 {
        match self {
            LinuxArch::X86_64 => object::elf::EM_X86_64,
            LinuxArch::Aarch64 => object::elf::EM_AARCH64,
        }
    }

    /// The libraries a binary for this CPU may need: glibc's own (libc, libm, libdl,
    /// libpthread, librt), libgcc_s, and this CPU's dynamic loader. Every glibc system has
    /// them; anything else (libstdc++, …) would have to be shipped beside the FMU's binary.
    pub fn allowed_libraries(self) -> [&'static str; 7] {
        let loader = match self {
            LinuxArch::X86_64 => "ld-linux-x86-64.so.2",
            LinuxArch::Aarch64 => "ld-linux-aarch64.so.1",
        };
        [
            "libc.so.6",
            "libm.so.6",
            "libdl.so.2",
            "libpthread.so.0",
            "librt.so.1",
            "libgcc_s.so.1",
            loader,
        ]
    }
}

/// What a Linux shared library requires of the loading machine.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ElfNeeds {
    /// The ELF header's `e_machine` (`object::elf::EM_X86_64`, `EM_AARCH64`, …).
    pub machine: u16,
    /// Every `GLIBC_x.y[.z]` version its symbols are bound to, parsed, ascending.
    pub glibc_versions: Vec<Vec<u32>>,
    /// Its `DT_NEEDED` libraries.
    pub libraries: Vec<String>,
}

impl ElfNeeds {
    /// The newest glibc version required (empty if none).
    pub fn newest_glibc(&self) -> Option<&[u32]> {
        self.glibc_versions.last().map(Vec::as_slice)
    }
}

/// What a Windows DLL imports and exports.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PeTables {
    /// Imported DLL names as written in the import table (sorted, unique).
    pub imported_dlls: Vec<String>,
    /// Exported symbol names (sorted).
    pub exports: Vec<String>,
    /// `true` for a DLL (not an executable).
    pub is_dll: bool,
}

fn version_numbers(s: &str) -> Option<Vec<u32>> {
    s.split('.').map(|p| p.parse().ok()).collect()
}

/// Reads the glibc version requirements and needed libraries of a 64-bit ELF shared object.
pub fn elf_needs(bytes: &[u8]) -> Result<ElfNeeds, String> {
    let file =
        ElfFile64::<Endianness>::parse(bytes).map_err(|e| format!("not a 64-bit ELF: {e}"))?;
    let endian = file.endian();
    let machine = file.elf_header().e_machine.get(endian);
    let sections = file.elf_section_table();
    let mut versions: Vec<Vec<u32>> = Vec::new();
    if let Some((mut needs, link)) = sections
        .gnu_verneed(endian, bytes)
        .map_err(|e| format!("bad .gnu.version_r: {e}"))?
    {
        let strings = sections
            .strings(endian, bytes, link)
            .map_err(|e| format!("bad version string table: {e}"))?;
        while let Some((_, mut aux)) = needs.next().map_err(|e| format!("bad verneed: {e}"))? {
            while let Some(a) = aux.next().map_err(|e| format!("bad vernaux: {e}"))? {
                let name = a.name(endian, strings).map_err(|e| e.to_string())?;
                let name = String::from_utf8_lossy(name);
                if let Some(v) = name.strip_prefix("GLIBC_").and_then(version_numbers) {
                    versions.push(v);
                }
            }
        }
    }
    versions.sort();
    versions.dedup();
    let mut libraries = Vec::new();
    if let Some((dynamic, link)) = sections
        .dynamic(endian, bytes)
        .map_err(|e| format!("bad .dynamic: {e}"))?
    {
        let strings = sections
            .strings(endian, bytes, link)
            .map_err(|e| format!("bad dynamic string table: {e}"))?;
        for d in dynamic {
            if d.d_tag(endian) == object::elf::DT_NEEDED {
                let name = d
                    .string(endian, strings)
                    .map_err(|e| format!("bad DT_NEEDED: {e}"))?;
                libraries.push(String::from_utf8_lossy(name).into_owned());
            }
        }
    }
    Ok(ElfNeeds {
        machine,
        glibc_versions: versions,
        libraries,
    })
}

/// Reads the import and export tables of a PE file (a Windows DLL or executable).
pub fn pe_tables(bytes: &[u8]) -> Result<PeTables, String> {
    let file = object::File::parse(bytes).map_err(|e| format!("not an object file: {e}"))?;
    if !matches!(file.format(), object::BinaryFormat::Pe) {
        return Err(format!("not a PE file but {:?}", file.format()));
    }
    let mut imported_dlls: Vec<String> = file
        .imports()
        .map_err(|e| format!("bad import table: {e}"))?
        .iter()
        .map(|i| String::from_utf8_lossy(i.library()).into_owned())
        .collect();
    imported_dlls.sort_by_key(|d| d.to_ascii_lowercase());
    imported_dlls.dedup_by_key(|d| d.to_ascii_lowercase());
    let mut exports: Vec<String> = file
        .exports()
        .map_err(|e| format!("bad export table: {e}"))?
        .iter()
        .map(|e| String::from_utf8_lossy(e.name()).into_owned())
        .collect();
    exports.sort();
    Ok(PeTables {
        imported_dlls,
        exports,
        is_dll: file.kind() == ObjectKind::Dynamic,
    })
}

/// Checks a Linux FMU binary for `arch`: an ELF object for that CPU, no glibc symbol version
/// above [`GLIBC_BASELINE`], no needed library beyond [`LinuxArch::allowed_libraries`], and
/// every function of [`FMI2_FUNCTIONS`] exported. Returns what it read, or why the binary
/// would not load on the baseline (checked in that order).
pub fn check_linux(bytes: &[u8], arch: LinuxArch) -> Result<ElfNeeds, String> {
    let needs = elf_needs(bytes)?;
    if needs.machine != arch.e_machine() {
        return Err(format!(
            "an ELF object for machine {} instead of {arch:?} ({})",
            needs.machine,
            arch.e_machine()
        ));
    }
    let too_new = baseline_excess(&needs);
    if !too_new.is_empty() {
        let (major, minor) = GLIBC_BASELINE;
        return Err(format!(
            "needs {} (newer than the GLIBC_{major}.{minor} baseline)",
            too_new.join(", ")
        ));
    }
    let allowed = arch.allowed_libraries();
    let foreign: Vec<&String> = needs
        .libraries
        .iter()
        .filter(|l| !allowed.contains(&l.as_str()))
        .collect();
    if !foreign.is_empty() {
        return Err(format!(
            "needs libraries that would have to be shipped beside it: {foreign:?}"
        ));
    }
    let exports = elf_exports(bytes)?;
    let missing: Vec<&&str> = FMI2_FUNCTIONS
        .iter()
        .filter(|f| exports.binary_search_by(|e| e.as_str().cmp(f)).is_err())
        .collect();
    if !missing.is_empty() {
        return Err(format!("does not export {missing:?}"));
    }
    Ok(needs)
}

/// The names a Linux shared object exports (its dynamic symbols defined in it), sorted.
pub fn elf_exports(bytes: &[u8]) -> Result<Vec<String>, String> {
    let file = object::File::parse(bytes).map_err(|e| format!("not an object file: {e}"))?;
    let mut exports: Vec<String> = file
        .exports()
        .map_err(|e| format!("bad dynamic symbol table: {e}"))?
        .iter()
        .map(|e| String::from_utf8_lossy(e.name()).into_owned())
        .collect();
    exports.sort();
    Ok(exports)
}

/// The glibc versions of `needs` above [`GLIBC_BASELINE`], as `GLIBC_x.y` names.
fn baseline_excess(needs: &ElfNeeds) -> Vec<String> {
    let (major, minor) = GLIBC_BASELINE;
    needs
        .glibc_versions
        .iter()
        .filter(|v| v.as_slice() > [major, minor].as_slice())
        .map(|v| glibc_name(v))
        .collect()
}

/// Checks a win64 FMU binary: a DLL that imports Windows system DLLs only and exports every
/// FMI 2.0 Co-Simulation function under its plain name.
pub fn check_windows(bytes: &[u8]) -> Result<PeTables, String> {
    let t = pe_tables(bytes)?;
    if !t.is_dll {
        return Err("not a DLL".into());
    }
    let foreign: Vec<&String> = t
        .imported_dlls
        .iter()
        .filter(|d| {
            let d = d.to_ascii_lowercase();
            !(WINDOWS_SYSTEM_DLLS.contains(&d.as_str()) || d.starts_with("api-ms-win-"))
        })
        .collect();
    if !foreign.is_empty() {
        return Err(format!(
            "imports non-system DLLs that would have to be shipped beside it: {foreign:?}"
        ));
    }
    let missing: Vec<&&str> = FMI2_FUNCTIONS
        .iter()
        .filter(|f| t.exports.binary_search_by(|e| e.as_str().cmp(f)).is_err())
        .collect();
    if !missing.is_empty() {
        return Err(format!("does not export {missing:?}"));
    }
    Ok(t)
}

fn join(v: &[u32]) -> String {
    v.iter().map(u32::to_string).collect::<Vec<_>>().join(".")
}

/// `GLIBC_2.17`-style rendering of a parsed version.
pub fn glibc_name(v: &[u32]) -> String {
    format!("GLIBC_{}", join(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions_parse_and_compare_numerically() {
        assert_eq!(version_numbers("2.2.5"), Some(vec![2, 2, 5]));
        assert_eq!(version_numbers("2.x"), None);
        // 2.4 < 2.17 numerically although "2.4" > "2.17" as strings: the baseline check
        // passes 2.4 and 2.17 and refuses 2.18 and 2.34.
        let needs = |v: &[&str]| ElfNeeds {
            machine: object::elf::EM_X86_64,
            glibc_versions: v.iter().map(|s| version_numbers(s).unwrap()).collect(),
            libraries: vec![],
        };
        assert!(baseline_excess(&needs(&["2.2.5", "2.4", "2.17"])).is_empty());
        assert_eq!(
            baseline_excess(&needs(&["2.4", "2.18", "2.34"])),
            ["GLIBC_2.18", "GLIBC_2.34"]
        );
    }

    #[test]
    fn non_binaries_are_rejected() {
        assert!(elf_needs(b"not an elf").is_err());
        assert!(pe_tables(b"MZ but nothing else").is_err());
    }
}
