//! Reading an SSP (System Structure and Parameterization 1.0) package the way a tool that
//! imports it does: the components of its `SystemStructure.ssd` with their FMUs and parameter
//! bindings, the connections, the DefaultExperiment, and the communication step a tool finds
//! in it; then running it with [`crate::cosim::cosimulate`].
//!
//! SSP 1.0 has no attribute for the communication step. A tool takes it from its own
//! annotation: OMSimulator reads `<oms:FixedStepMaster stepSize="…">` in the system's
//! `org.openmodelica` annotation (and stops if there is none); fmpy and others take a step from
//! the user. [`Ssp::step_size`] is that annotation's value; [`Ssp::fmu_step_sizes`] the
//! `<DefaultExperiment stepSize>` of each FMU (FMI's own place for a recommended step).
//!
//! Only what the project's SSPs use is read: one system of FMU components (no nested systems,
//! no parameter mappings), `.ssv` parameter sets bound on a component (names as in its FMU)
//! or on the system (names prefixed with the component and a dot), Real, Integer and Boolean
//! parameters.

use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use crate::cosim::{Component, Connection, CosimOptions, CosimResult};
use crate::fmu::Fmu;
use crate::simulate::StartValue;
use crate::HarnessError;

/// One component of the system.
#[derive(Debug, Clone, PartialEq)]
pub struct SspComponent {
    /// Its name in the SSD (the prefix of its variables).
    pub name: String,
    /// The FMU, unpacked from the package.
    pub fmu_path: PathBuf,
    /// Its parameter values: the system's bindings for it, then its own (which win).
    pub parameters: Vec<(String, StartValue)>,
}

/// An SSP package, unpacked into a temporary directory that lives as long as it.
#[derive(Debug)]
pub struct Ssp {
    _dir: tempfile::TempDir,
    /// The system's name.
    pub name: String,
    /// The components, in the SSD's order.
    pub components: Vec<SspComponent>,
    /// The connections, `"component.connector"` to `"component.connector"`.
    pub connections: Vec<Connection>,
    /// `<ssd:DefaultExperiment startTime>` (0 if absent).
    pub start_time: f64,
    /// `<ssd:DefaultExperiment stopTime>`.
    pub stop_time: Option<f64>,
    /// The communication step of the system's OMSimulator annotation
    /// (`oms:FixedStepMaster/@stepSize`).
    pub step_size: Option<f64>,
}

fn bad(what: impl Into<String>) -> HarnessError {
    HarnessError::InvalidArgument(what.into())
}

fn xml_error(file: &str, e: impl std::fmt::Display) -> HarnessError {
    bad(format!("{file}: {e}"))
}

/// The attribute `name` of `e`, unescaped.
fn attr(e: &BytesStart<'_>, name: &str, file: &str) -> Result<Option<String>, HarnessError> {
    match e.try_get_attribute(name).map_err(|x| xml_error(file, x))? {
        Some(a) => Ok(Some(
            a.unescape_value()
                .map_err(|x| xml_error(file, x))?
                .into_owned(),
        )),
        None => Ok(None),
    }
}

fn number(v: Option<String>, what: &str, file: &str) -> Result<Option<f64>, HarnessError> {
    v.map(|s| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| bad(format!("{file}: {what} = {s:?} is not a number")))
    })
    .transpose()
}

/// The parameters of a `.ssv` parameter set.
fn parameter_set(path: &Path) -> Result<Vec<(String, StartValue)>, HarnessError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| xml_error(&file, e))?;
    let mut reader = Reader::from_str(&text);
    let mut out = Vec::new();
    let mut current: Option<String> = None;
    loop {
        match reader.read_event().map_err(|e| xml_error(&file, e))? {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) => match e.local_name().as_ref() {
                b"Parameter" => current = attr(&e, "name", &file)?,
                kind @ (b"Real" | b"Integer" | b"Boolean" | b"String") => {
                    let Some(name) = current.clone() else {
                        continue;
                    };
                    let v = attr(&e, "value", &file)?
                        .ok_or_else(|| bad(format!("{file}: parameter {name} has no value")))?;
                    let parse_err = || bad(format!("{file}: parameter {name} = {v:?}"));
                    let value = match kind {
                        b"Real" => StartValue::Real(v.trim().parse().map_err(|_| parse_err())?),
                        b"Integer" => {
                            StartValue::Integer(v.trim().parse().map_err(|_| parse_err())?)
                        }
                        b"Boolean" => StartValue::Boolean(match v.trim() {
                            "true" | "1" => true,
                            "false" | "0" => false,
                            _ => return Err(parse_err()),
                        }),
                        _ => StartValue::String(v.clone()),
                    };
                    out.push((name, value));
                }
                _ => {}
            },
            Event::End(e) if e.local_name().as_ref() == b"Parameter" => current = None,
            _ => {}
        }
    }
    Ok(out)
}

/// Unpacks a ZIP archive into `dir`.
fn unzip(path: &Path, dir: &Path) -> Result<(), HarnessError> {
    let file = std::fs::File::open(path).map_err(|e| xml_error(&path.display().to_string(), e))?;
    let mut archive =
        zip::ZipArchive::new(file).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    archive
        .extract(dir)
        .map_err(|e| bad(format!("{}: {e}", path.display())))
}

impl Ssp {
    /// Unpacks and reads the package at `path`.
    pub fn open(path: &Path) -> Result<Ssp, HarnessError> {
        let dir = tempfile::tempdir().map_err(|e| bad(format!("temporary directory: {e}")))?;
        unzip(path, dir.path())?;
        let ssd_path = dir.path().join("SystemStructure.ssd");
        let file = ssd_path.display().to_string();
        let text = std::fs::read_to_string(&ssd_path).map_err(|e| xml_error(&file, e))?;
        let mut reader = Reader::from_str(&text);
        let mut name = String::new();
        let mut components: Vec<SspComponent> = Vec::new();
        let mut own_bindings: Vec<Vec<PathBuf>> = Vec::new();
        let mut system_bindings: Vec<PathBuf> = Vec::new();
        let mut connections = Vec::new();
        let (mut start_time, mut stop_time, mut step_size) = (0.0, None, None);
        // Depth of <ssd:Component> we are in (bindings inside it are the component's).
        let mut in_component = false;
        let mut systems = 0usize;
        loop {
            let event = reader.read_event().map_err(|e| xml_error(&file, e))?;
            let (e, empty) = match &event {
                Event::Eof => break,
                Event::Start(e) => (e, false),
                Event::Empty(e) => (e, true),
                Event::End(e) => {
                    match e.local_name().as_ref() {
                        b"Component" => in_component = false,
                        b"System" => systems = systems.saturating_sub(1),
                        _ => {}
                    }
                    continue;
                }
                _ => continue,
            };
            match e.local_name().as_ref() {
                b"System" => {
                    systems += 1;
                    if systems > 1 {
                        return Err(bad(format!("{file}: nested systems are not supported")));
                    }
                    name = attr(e, "name", &file)?.unwrap_or_default();
                    if empty {
                        systems -= 1;
                    }
                }
                b"Component" => {
                    let cname = attr(e, "name", &file)?
                        .ok_or_else(|| bad(format!("{file}: a component has no name")))?;
                    let source = attr(e, "source", &file)?
                        .ok_or_else(|| bad(format!("{file}: component {cname} has no source")))?;
                    components.push(SspComponent {
                        name: cname,
                        fmu_path: dir.path().join(source),
                        parameters: Vec::new(),
                    });
                    own_bindings.push(Vec::new());
                    in_component = !empty;
                }
                b"ParameterBinding" => {
                    let Some(source) = attr(e, "source", &file)? else {
                        return Err(bad(format!(
                            "{file}: a ParameterBinding without a source (inline values are \
                             not supported)"
                        )));
                    };
                    let p = dir.path().join(source);
                    match (in_component, own_bindings.last_mut()) {
                        (true, Some(b)) => b.push(p),
                        _ => system_bindings.push(p),
                    }
                }
                b"Connection" => {
                    let get = |k: &str| {
                        attr(e, k, &file)?
                            .ok_or_else(|| bad(format!("{file}: a Connection has no {k}")))
                    };
                    connections.push(Connection::new(
                        format!("{}.{}", get("startElement")?, get("startConnector")?),
                        format!("{}.{}", get("endElement")?, get("endConnector")?),
                    ));
                }
                b"DefaultExperiment" => {
                    start_time =
                        number(attr(e, "startTime", &file)?, "startTime", &file)?.unwrap_or(0.0);
                    stop_time = number(attr(e, "stopTime", &file)?, "stopTime", &file)?;
                }
                b"FixedStepMaster" => {
                    step_size = number(attr(e, "stepSize", &file)?, "stepSize", &file)?;
                }
                _ => {}
            }
        }
        for p in &system_bindings {
            for (full, value) in parameter_set(p)? {
                let Some((c, v)) = full.split_once('.') else {
                    continue;
                };
                if let Some(comp) = components.iter_mut().find(|k| k.name == c) {
                    comp.parameters.push((v.to_string(), value));
                }
            }
        }
        for (comp, bindings) in components.iter_mut().zip(&own_bindings) {
            for p in bindings {
                for (n, value) in parameter_set(p)? {
                    comp.parameters.retain(|(k, _)| *k != n);
                    comp.parameters.push((n, value));
                }
            }
        }
        Ok(Ssp {
            _dir: dir,
            name,
            components,
            connections,
            start_time,
            stop_time,
            step_size,
        })
    }

    /// The FMUs of the components, opened, in component order.
    pub fn fmus(&self) -> Result<Vec<Fmu>, HarnessError> {
        self.components
            .iter()
            .map(|c| Fmu::open(&c.fmu_path))
            .collect()
    }

    /// The `<DefaultExperiment stepSize>` of each component's FMU (`None` where it has none).
    pub fn fmu_step_sizes(&self, fmus: &[Fmu]) -> Vec<Option<f64>> {
        fmus.iter()
            .map(|f| {
                f.model_description()
                    .default_experiment
                    .as_ref()
                    .and_then(|d| d.step_size)
            })
            .collect()
    }

    /// Runs the system with `fmus` (from [`Ssp::fmus`]) and `options` (its start and stop time
    /// as given; the caller takes them from the package or not), recording `options.outputs`.
    pub fn run(&self, fmus: &[Fmu], options: &CosimOptions) -> Result<CosimResult, HarnessError> {
        let components: Vec<Component<'_>> = self
            .components
            .iter()
            .zip(fmus)
            .map(|(c, fmu)| {
                c.parameters
                    .iter()
                    .fold(Component::new(c.name.clone(), fmu), |k, (n, v)| {
                        k.with(n.clone(), v.clone())
                    })
            })
            .collect();
        crate::cosim::cosimulate(&components, &self.connections, options)
    }
}
