//! Opening an FMU: unpacking, parsing `modelDescription.xml`, loading the binary.

use std::ffi::CStr;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use libloading::Library;

use crate::ffi::Fmi2Functions;
use crate::ffi3::Fmi3Functions;
use crate::instance::{Instance, Interface};
use crate::instance3::Instance3;
use crate::model_description::ModelDescription;
use crate::{FmiInstance, HarnessError};

/// Name of the `binaries/` sub-folder for this platform (FMI 2.0 §2.3). FMI 2.0 names no
/// folder for 64-bit Arm Linux; there this is FMI 3.0's `aarch64-linux` (where our FMI 3.0
/// FMUs carry that binary), and an FMI 2.0 archive is opened with [`Fmu::open_with_binary`].
pub fn platform_folder() -> &'static str {
    if cfg!(all(target_os = "linux", target_arch = "aarch64")) {
        "aarch64-linux"
    } else if cfg!(all(target_os = "linux", target_pointer_width = "64")) {
        "linux64"
    } else if cfg!(all(target_os = "linux", target_pointer_width = "32")) {
        "linux32"
    } else if cfg!(all(target_os = "windows", target_pointer_width = "64")) {
        "win64"
    } else if cfg!(all(target_os = "windows", target_pointer_width = "32")) {
        "win32"
    } else if cfg!(target_os = "macos") {
        "darwin64"
    } else {
        "unknown"
    }
}

/// Name of the `binaries/` sub-folder for this platform in an FMI 3.0 FMU (its platform
/// tuple, FMI 3.0 §2.5.1.4: `x86_64-linux`, `x86_64-windows`, `aarch64-darwin`, …).
pub fn platform_tuple() -> &'static str {
    let arch = if cfg!(target_arch = "x86_64") {
        "x86_64"
    } else if cfg!(target_arch = "x86") {
        "x86"
    } else if cfg!(target_arch = "aarch64") {
        "aarch64"
    } else if cfg!(target_arch = "arm") {
        "aarch32"
    } else {
        "unknown"
    };
    match (arch, std::env::consts::OS) {
        ("x86_64", "linux") => "x86_64-linux",
        ("x86_64", "windows") => "x86_64-windows",
        ("x86_64", "macos") => "x86_64-darwin",
        ("x86", "linux") => "x86-linux",
        ("x86", "windows") => "x86-windows",
        ("aarch64", "linux") => "aarch64-linux",
        ("aarch64", "windows") => "aarch64-windows",
        ("aarch64", "macos") => "aarch64-darwin",
        ("aarch32", "linux") => "aarch32-linux",
        _ => "unknown",
    }
}

/// File extension of shared libraries on this platform (`so`, `dll`, `dylib`).
pub fn shared_library_extension() -> &'static str {
    std::env::consts::DLL_EXTENSION
}

/// State shared by an [`Fmu`] and all its instances.
///
/// Field order matters for drop order only in that `functions` must never be
/// used after `library` is dropped; nothing here calls them on drop.
pub(crate) struct FmuInner {
    pub(crate) model_description: ModelDescription,
    pub(crate) api: Api,
    /// Keeps the binary loaded while `functions` is reachable.
    _library: Library,
    pub(crate) library_path: PathBuf,
    pub(crate) unpack_dir: PathBuf,
    pub(crate) resource_uri: String,
    pub(crate) live_instances: AtomicUsize,
    pub(crate) version: String,
    pub(crate) types_platform: String,
    /// Deleted (recursively) when the last reference goes away, i.e. after
    /// the library has been unloaded (fields drop in declaration order).
    _temp_dir: Option<tempfile::TempDir>,
}

/// The function table of the FMU's edition.
pub(crate) enum Api {
    /// An FMI 2.0 FMU.
    Fmi2(Fmi2Functions),
    /// An FMI 3.0 FMU.
    Fmi3(Fmi3Functions),
}

impl FmuInner {
    /// The FMI 2.0 functions (None for an FMI 3.0 FMU).
    pub(crate) fn fmi2(&self) -> Option<&Fmi2Functions> {
        match &self.api {
            Api::Fmi2(f) => Some(f),
            Api::Fmi3(_) => None,
        }
    }

    /// The FMI 3.0 functions (None for an FMI 2.0 FMU).
    pub(crate) fn fmi3(&self) -> Option<&Fmi3Functions> {
        match &self.api {
            Api::Fmi3(f) => Some(f),
            Api::Fmi2(_) => None,
        }
    }
}

/// An opened FMU (FMI 2.0 or FMI 3.0, by the `fmiVersion` of its model description):
/// unpacked files, parsed model description and loaded binary.
///
/// Cheap to share: instances keep the FMU's library and files alive on their
/// own, so an [`Instance`] may outlive the `Fmu` it came from. `Fmu` is
/// `Send + Sync`; several threads may instantiate from the same `Fmu`.
pub struct Fmu {
    pub(crate) inner: Arc<FmuInner>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("model_name", &self.inner.model_description.model_name)
            .field("library", &self.inner.library_path)
            .field("unpack_dir", &self.inner.unpack_dir)
            .finish()
    }
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> HarnessError + '_ {
    move |source| HarnessError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Extracts `archive` into `dest`, refusing entries that would escape `dest`
/// and symbolic links.
fn unzip(archive_path: &Path, dest: &Path) -> Result<(), HarnessError> {
    let zip_err = |source| HarnessError::Zip {
        path: archive_path.to_path_buf(),
        source,
    };
    let file = fs::File::open(archive_path).map_err(io_err(archive_path))?;
    let mut archive = zip::ZipArchive::new(io::BufReader::new(file)).map_err(zip_err)?;
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).map_err(zip_err)?;
        let rel = entry
            .enclosed_name()
            .ok_or_else(|| HarnessError::UnsafeArchiveEntry(entry.name().to_string()))?;
        const S_IFMT: u32 = 0o170000;
        const S_IFLNK: u32 = 0o120000;
        if entry.unix_mode().is_some_and(|m| m & S_IFMT == S_IFLNK) {
            return Err(HarnessError::UnsafeArchiveEntry(entry.name().to_string()));
        }
        let out = dest.join(&rel);
        if entry.is_dir() {
            fs::create_dir_all(&out).map_err(io_err(&out))?;
            continue;
        }
        if let Some(parent) = out.parent() {
            fs::create_dir_all(parent).map_err(io_err(parent))?;
        }
        let mut f = fs::File::create(&out).map_err(io_err(&out))?;
        io::copy(&mut entry, &mut f).map_err(io_err(&out))?;
    }
    Ok(())
}

impl Fmu {
    /// Opens a `.fmu` archive: unzips it into a temporary directory (deleted
    /// when the `Fmu` and all its instances are gone), parses
    /// `modelDescription.xml` and loads
    /// `binaries/<platform>/<modelIdentifier>.<ext>` (FMI 3.0: `binaries/<platform tuple>/`).
    pub fn open(path: &Path) -> Result<Fmu, HarnessError> {
        let temp = tempfile::Builder::new()
            .prefix("fmi-harness-")
            .tempdir()
            .map_err(io_err(&std::env::temp_dir()))?;
        unzip(path, temp.path())?;
        let dir = temp.path().to_path_buf();
        Self::load(dir, Some(temp), None)
    }

    /// Like [`Fmu::open`], but loads `library` instead of the archive's
    /// `binaries/<platform>/` binary: for a platform the archive has no folder for (an FMI 2.0
    /// FMU on aarch64 Linux, whose binary ships in the FMI 3.0 FMU only), with the same
    /// library built for it. The archive's `resources/` is still the resource location.
    pub fn open_with_binary(path: &Path, library: &Path) -> Result<Fmu, HarnessError> {
        let library = std::path::absolute(library).map_err(io_err(library))?;
        let temp = tempfile::Builder::new()
            .prefix("fmi-harness-")
            .tempdir()
            .map_err(io_err(&std::env::temp_dir()))?;
        unzip(path, temp.path())?;
        let dir = temp.path().to_path_buf();
        Self::load(dir, Some(temp), Some(library))
    }

    /// Opens an already unpacked FMU directory (containing
    /// `modelDescription.xml`, `binaries/`, optionally `resources/`). The
    /// directory is not modified or deleted.
    pub fn open_unpacked(dir: &Path) -> Result<Fmu, HarnessError> {
        let dir = std::path::absolute(dir).map_err(io_err(dir))?;
        Self::load(dir, None, None)
    }

    fn load(
        dir: PathBuf,
        temp: Option<tempfile::TempDir>,
        library: Option<PathBuf>,
    ) -> Result<Fmu, HarnessError> {
        let md_path = dir.join("modelDescription.xml");
        let xml = fs::read_to_string(&md_path).map_err(io_err(&md_path))?;
        let model_description = ModelDescription::parse(&xml)?;
        if model_description.fmi3().is_some() {
            return Self::load3(dir, temp, model_description);
        }
        let cs = model_description.co_simulation()?;
        let id = &cs.model_identifier;
        let library_path = match library {
            Some(l) => l,
            None => library_path(&dir, platform_folder(), id)?,
        };
        let library = open_library(&library_path)?;
        // SAFETY: the library is an FMI 2.0 binary (that is what the FMU
        // claims, and we check the types platform right below before any
        // other function is called); the table is stored next to the library
        // in `FmuInner`, which keeps the library loaded as long as the table
        // is reachable.
        let mut functions =
            unsafe { Fmi2Functions::load(&library) }.map_err(missing(&library_path))?;
        // The model-exchange functions are those of this binary only if <ModelExchange> names
        // the same one (FMI 2.0 allows a separate binary per interface; not supported here).
        if model_description
            .model_exchange
            .as_ref()
            .is_none_or(|me| me.model_identifier != *id)
        {
            functions.model_exchange = None;
        }
        // SAFETY: both functions take no arguments and return a pointer to a
        // static NUL-terminated string (FMI 2.0 §2.1.4); NULL is handled.
        let (types_platform, version) = unsafe {
            (
                c_str_or_empty((functions.get_types_platform)()),
                c_str_or_empty((functions.get_version)()),
            )
        };
        if types_platform != "default" {
            return Err(HarnessError::Incompatible(format!(
                "fmi2GetTypesPlatform returned {types_platform:?}, expected \"default\""
            )));
        }
        if !version.starts_with("2.") && version != "2" {
            return Err(HarnessError::Incompatible(format!(
                "fmi2GetVersion returned {version:?}, expected \"2.0\""
            )));
        }
        let resource_uri = crate::uri::file_uri(&dir.join("resources"))?;
        Ok(Fmu {
            inner: Arc::new(FmuInner {
                model_description,
                api: Api::Fmi2(functions),
                _library: library,
                library_path,
                unpack_dir: dir,
                resource_uri,
                live_instances: AtomicUsize::new(0),
                version,
                types_platform,
                _temp_dir: temp,
            }),
        })
    }

    /// [`Fmu::load`] of an FMI 3.0 FMU: the binary of `<CoSimulation>`'s modelIdentifier
    /// (else `<ModelExchange>`'s) in `binaries/<platform tuple>/`; the Model Exchange
    /// functions are used only if `<ModelExchange>` names the same binary.
    fn load3(
        dir: PathBuf,
        temp: Option<tempfile::TempDir>,
        model_description: ModelDescription,
    ) -> Result<Fmu, HarnessError> {
        let d3 = model_description
            .fmi3()
            .ok_or(HarnessError::NotCoSimulation)?;
        let id = d3.model_identifier().ok_or_else(|| {
            HarnessError::ModelDescription(
                "(FMI 3.0) neither <CoSimulation> nor <ModelExchange>: no binary to load".into(),
            )
        })?;
        let me = d3
            .model_exchange
            .as_ref()
            .is_some_and(|m| m.model_identifier == id);
        let cs = d3.co_simulation.is_some();
        let library_path = library_path(&dir, platform_tuple(), id)?;
        let library = open_library(&library_path)?;
        // SAFETY: the model description says this is an FMI 3.0 binary, whose symbols have
        // the prototypes of fmi3FunctionTypes.h (the version is checked right below, before
        // anything else is called); the table is kept next to the library in `FmuInner`.
        let functions =
            unsafe { Fmi3Functions::load(&library, me, cs) }.map_err(missing(&library_path))?;
        // SAFETY: no arguments; returns a pointer to a static NUL-terminated string (or NULL).
        let version = unsafe { c_str_or_empty((functions.get_version)()) };
        if !version.starts_with("3.") {
            return Err(HarnessError::Incompatible(format!(
                "fmi3GetVersion returned {version:?}, expected \"3.0\""
            )));
        }
        // FMI 3.0 passes the resources folder as an absolute path with a trailing separator.
        let mut resource = dir.join("resources").into_os_string();
        resource.push(std::path::MAIN_SEPARATOR_STR);
        let resource_uri = resource.into_string().map_err(|p| {
            HarnessError::InvalidArgument(format!("resource path {p:?} is not UTF-8"))
        })?;
        Ok(Fmu {
            inner: Arc::new(FmuInner {
                model_description,
                api: Api::Fmi3(functions),
                _library: library,
                library_path,
                unpack_dir: dir,
                resource_uri,
                live_instances: AtomicUsize::new(0),
                version,
                types_platform: String::new(),
                _temp_dir: temp,
            }),
        })
    }

    /// The major FMI version of the FMU: 2 or 3.
    pub fn fmi_major(&self) -> u8 {
        self.inner.model_description.fmi_major()
    }

    /// The parsed `modelDescription.xml`.
    pub fn model_description(&self) -> &ModelDescription {
        &self.inner.model_description
    }

    /// Shortcut for `model_description().vr(name)`.
    pub fn vr(&self, name: &str) -> Result<u32, HarnessError> {
        self.inner.model_description.vr(name)
    }

    /// The directory the FMU is unpacked in.
    pub fn unpack_dir(&self) -> &Path {
        &self.inner.unpack_dir
    }

    /// The loaded shared library's path.
    pub fn library_path(&self) -> &Path {
        &self.inner.library_path
    }

    /// The `fmuResourceLocation` URI passed to `fmi2Instantiate` (FMI 3.0: the
    /// `resourcePath` passed to `fmi3Instantiate…`, an absolute path ending in a separator).
    pub fn resource_uri(&self) -> &str {
        &self.inner.resource_uri
    }

    /// What `fmi2GetVersion` (`fmi3GetVersion`) returned.
    pub fn version(&self) -> &str {
        &self.inner.version
    }

    /// What `fmi2GetTypesPlatform` returned (empty for FMI 3.0, which has none).
    pub fn types_platform(&self) -> &str {
        &self.inner.types_platform
    }

    /// The raw FMI 2.0 function table (for negative tests).
    ///
    /// # Panics
    /// For an FMI 3.0 FMU (see [`Fmu::functions3`]).
    pub fn functions(&self) -> &Fmi2Functions {
        self.inner
            .fmi2()
            .expect("Fmu::functions of an FMI 3.0 FMU: use Fmu::functions3")
    }

    /// The raw FMI 3.0 function table, `None` for an FMI 2.0 FMU.
    pub fn functions3(&self) -> Option<&Fmi3Functions> {
        self.inner.fmi3()
    }

    /// Number of live instances created from this FMU.
    pub fn live_instances(&self) -> usize {
        self.inner.live_instances.load(Ordering::SeqCst)
    }

    /// Instantiates the FMU as a Co-Simulation slave with the GUID from
    /// `modelDescription.xml` (see [`Instance`] for the callbacks passed).
    /// `logging_on` is the `loggingOn` argument of `fmi2Instantiate`; log
    /// records are collected in the instance either way.
    pub fn instantiate(
        &self,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Instance, HarnessError> {
        let guid = self.inner.model_description.guid.clone();
        Instance::new(
            Arc::clone(&self.inner),
            instance_name,
            &guid,
            logging_on,
            false,
            Interface::CoSimulation,
        )
    }

    /// Like [`Fmu::instantiate`] but with an arbitrary GUID (for negative
    /// tests: a compliant FMU must refuse a wrong GUID).
    pub fn instantiate_with_guid(
        &self,
        instance_name: &str,
        guid: &str,
        logging_on: bool,
    ) -> Result<Instance, HarnessError> {
        Instance::new(
            Arc::clone(&self.inner),
            instance_name,
            guid,
            logging_on,
            false,
            Interface::CoSimulation,
        )
    }

    /// Like [`Fmu::instantiate`], additionally echoing every log record to
    /// stderr as it arrives.
    pub fn instantiate_echo(
        &self,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Instance, HarnessError> {
        let guid = self.inner.model_description.guid.clone();
        Instance::new(
            Arc::clone(&self.inner),
            instance_name,
            &guid,
            logging_on,
            true,
            Interface::CoSimulation,
        )
    }
}

impl Fmu {
    /// Instantiates the FMU for Model Exchange (`fmuType` = fmi2ModelExchange) with the GUID
    /// from `modelDescription.xml`; the FMU must have a `<ModelExchange>` element and its
    /// binary the ten model-exchange functions (else [`HarnessError::Unsupported`]). The
    /// model-exchange calls are the `Instance` methods `set_time`, `set_continuous_states`,
    /// `get_derivatives`, `get_event_indicators`, `enter_event_mode`, `new_discrete_states`, ….
    pub fn instantiate_me(
        &self,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Instance, HarnessError> {
        self.instantiate_me_with(instance_name, logging_on, false)
    }

    /// Like [`Fmu::instantiate_me`]; with `echo`, every log record is also written to stderr
    /// as it arrives.
    pub fn instantiate_me_with(
        &self,
        instance_name: &str,
        logging_on: bool,
        echo: bool,
    ) -> Result<Instance, HarnessError> {
        let guid = self.inner.model_description.guid.clone();
        Instance::new(
            Arc::clone(&self.inner),
            instance_name,
            &guid,
            logging_on,
            echo,
            Interface::ModelExchange,
        )
    }

    /// Whether the FMU can be instantiated for Model Exchange (a `<ModelExchange>` element and
    /// the model-exchange functions in the binary).
    pub fn supports_model_exchange(&self) -> bool {
        self.inner.model_description.model_exchange.is_some()
            && match &self.inner.api {
                Api::Fmi2(f) => f.model_exchange.is_some(),
                Api::Fmi3(f) => f.model_exchange.is_some(),
            }
    }

    /// Instantiates an FMI 3.0 FMU (`fmi3InstantiateCoSimulation` or
    /// `fmi3InstantiateModelExchange`) with the `instantiationToken` of its model description;
    /// see [`Instance3`].
    pub fn instantiate3(
        &self,
        instance_name: &str,
        interface: Interface,
        logging_on: bool,
    ) -> Result<Instance3, HarnessError> {
        self.instantiate3_with(instance_name, interface, logging_on, false)
    }

    /// Like [`Fmu::instantiate3`]; with `echo`, every log record is also written to stderr.
    pub fn instantiate3_with(
        &self,
        instance_name: &str,
        interface: Interface,
        logging_on: bool,
        echo: bool,
    ) -> Result<Instance3, HarnessError> {
        Instance3::new(
            Arc::clone(&self.inner),
            instance_name,
            logging_on,
            echo,
            interface,
        )
    }

    /// Instantiates the FMU, of either edition, for `interface`, as the scalar-view instance
    /// the masters drive ([`FmiInstance`]).
    pub fn instantiate_any(
        &self,
        instance_name: &str,
        interface: Interface,
        logging_on: bool,
        echo: bool,
    ) -> Result<Box<dyn FmiInstance>, HarnessError> {
        let guid = &self.inner.model_description.guid;
        Ok(match self.fmi_major() {
            3 => Box::new(self.instantiate3_with(instance_name, interface, logging_on, echo)?),
            _ => Box::new(Instance::new(
                Arc::clone(&self.inner),
                instance_name,
                guid,
                logging_on,
                echo,
                interface,
            )?),
        })
    }
}

/// `binaries/<folder>/<id>.<ext>` of the unpacked FMU in `dir`, after checking the
/// modelIdentifier is a plain file name.
fn library_path(dir: &Path, folder: &str, id: &str) -> Result<PathBuf, HarnessError> {
    if id.is_empty() || id.contains(['/', '\\', '\0']) || id.starts_with('.') {
        return Err(HarnessError::ModelDescription(format!(
            "invalid modelIdentifier {id:?}"
        )));
    }
    Ok(dir
        .join("binaries")
        .join(folder)
        .join(format!("{id}.{}", shared_library_extension())))
}

/// The error of a symbol the binary at `path` does not export.
fn missing(path: &Path) -> impl FnOnce((&'static str, libloading::Error)) -> HarnessError + '_ {
    move |(name, source)| HarnessError::MissingSymbol {
        name,
        path: path.to_path_buf(),
        source,
    }
}

/// Loads the shared library with immediate binding, so unresolved
/// dependencies of the FMU binary surface here rather than mid-simulation.
fn open_library(path: &Path) -> Result<Library, HarnessError> {
    let lib_err = |source| HarnessError::Library {
        path: path.to_path_buf(),
        source,
    };
    if !path.is_file() {
        return Err(HarnessError::Io {
            path: path.to_path_buf(),
            source: io::Error::new(io::ErrorKind::NotFound, "FMU binary not found"),
        });
    }
    #[cfg(unix)]
    {
        use libloading::os::unix::{Library as UnixLibrary, RTLD_LOCAL, RTLD_NOW};
        // SAFETY: loading a library runs its initialisers; that is inherent
        // to importing an FMU, and FMU binaries are trusted test artefacts.
        // RTLD_LOCAL keeps its symbols from interposing on other libraries
        // (every FMU exports the same fmi2* names).
        let lib =
            unsafe { UnixLibrary::open(Some(path), RTLD_NOW | RTLD_LOCAL) }.map_err(lib_err)?;
        Ok(lib.into())
    }
    #[cfg(not(unix))]
    {
        // SAFETY: as above: running the library's initialisers is inherent
        // to importing an FMU.
        unsafe { Library::new(path) }.map_err(lib_err)
    }
}

/// Copies a static C string returned by the FMU.
///
/// # Safety
/// `p` must be NULL or a valid NUL-terminated string.
unsafe fn c_str_or_empty(p: *const std::os::raw::c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: non-NULL and NUL-terminated per the contract.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}
