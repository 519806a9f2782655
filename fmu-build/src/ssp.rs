//! `target/fmu/VehicleBridge.ssp`: the vehicle–bridge system as an SSP 1.0 package
//! (System Structure and Parameterization), so that SSP-aware tools run the same coupled
//! system as `railvib cosim`.
//!
//! The archive holds
//! * `SystemStructure.ssd`: the system `VehicleBridge` with the components `vehicle`
//!   (`resources/RailVehicle.fmu`) and `bridge` (`resources/RailBridge.fmu`), their connectors
//!   (the coupled variables, the recorded outputs and the parameters set) and the connections
//!   `vehicle.wheel_load[j] → bridge.force[j]`, `vehicle.x_wheelset[j] → bridge.x_load[j]`,
//!   `bridge.rail_z[j] → vehicle.rail_z[j]`; units; a DefaultExperiment covering the passage
//!   (a whole number of [`STEP`]s, as `railvib cosim` rounds its end time);
//! * `resources/vehicle.ssv`, `resources/bridge.ssv`: each component's parameters, bound on
//!   that component (`<ssd:ParameterBindings>` after its `<ssd:Connectors>`, the order of the
//!   SSP 1.0 schema), so their names are the FMU's own (`track_model`, `EI`, …). These are the
//!   bindings SSP importers apply by themselves (libcosim, the Open Simulation Platform's
//!   master, does; it ignores the system-level set, whose names are prefixed);
//! * `resources/parameters.ssv`: the same values as one set bound at the system level, so its
//!   names carry the component prefix (`vehicle.track_model`, `bridge.EI`, …);
//! * `resources/RailVehicle.fmu`, `resources/RailBridge.fmu` (stored, they are archives).
//!
//! A train of N coaches ([`SystemSetup::coaches`], `fmu-build --ssp-coaches N FILE`) is the
//! same system with the components `vehicle1` … `vehicleN` (all `resources/RailVehicle.fmu`,
//! coach c's `x_start` (c − 1)·d behind coach 1's, each bound to its own
//! `resources/vehicleC.ssv`) and one `bridge` with `n_loads = 4N`; coach c's wheelset j is the
//! bridge's load 4(c − 1) + j ([`railvib::bridge::system::train_connections`]).
//!
//! fmpy 0.3.32's `simulate_ssp` reads the SSD but applies none of its ParameterBindings; pass
//! it `parameter_set=read_ssv(ssp, resource="resources/parameters.ssv")` (it matches names by
//! the component prefix). It sets every parameter through its type's setter, so only Real and
//! Integer parameters are used here (it would turn any Boolean string into `true`).

use railvib::bridge::BridgeParams;
use railvib::params::Params;
use railvib::xml::{escape, real};
use std::fmt::Write as _;
use std::fs;
use std::io::Write as _;
use std::path::Path;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// Name of the SSD's system and of the parameter set.
pub const SYSTEM_NAME: &str = "VehicleBridge";
/// The system-level parameter set inside the archive (names prefixed with the component).
pub const SSV_PATH: &str = "resources/parameters.ssv";
/// The vehicle's parameter set, bound on the component `vehicle` (unprefixed names).
pub const VEHICLE_SSV_PATH: &str = "resources/vehicle.ssv";
/// The bridge's parameter set, bound on the component `bridge` (unprefixed names).
pub const BRIDGE_SSV_PATH: &str = "resources/bridge.ssv";
/// The components of the one-coach system: name in the SSD, FMU inside the archive, its own
/// parameter set ([`SystemSetup::components`] for a train).
pub const COMPONENTS: [(&str, &str, &str); 2] = [
    ("vehicle", "resources/RailVehicle.fmu", VEHICLE_SSV_PATH),
    ("bridge", "resources/RailBridge.fmu", BRIDGE_SSV_PATH),
];
/// The vehicle FMU inside the archive.
const VEHICLE_FMU_PATH: &str = "resources/RailVehicle.fmu";
/// Communication step the DefaultExperiment's stop time is a whole multiple of, s (the step
/// held-input masters need, see the comment in the SSD).
pub const STEP: f64 = 1e-4;
/// The communication step written where OMSimulator reads it (`oms:FixedStepMaster`): the
/// largest whole fraction of [`STEP`] at which a master like OMSimulator's (Jacobi, exact
/// first-order input derivatives) gives every printed figure of the passage within 0.5 % of
/// the monolithic reference (`tests/integration/ssp_tools.rs`).
pub const TOOL_STEP: f64 = 5e-5;

/// The parameters written into `parameters.ssv` and the passage the DefaultExperiment covers.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemSetup {
    /// Vehicle speed, m/s (`vehicle.speed`).
    pub speed: f64,
    /// Position of the leading wheelset at t = 0, m (`vehicle.x_start`, < 0: before the span).
    pub x_start: f64,
    /// The span: `bridge.L`, `bridge.EI`, `bridge.mu`, `bridge.zeta`, `bridge.n_modes`.
    pub bridge: BridgeParams,
    /// Distance from the leading to the last wheelset, m (for the DefaultExperiment only).
    pub wheelbase: f64,
    /// N — coaches, 1 … 16 (1: the components `vehicle` and `bridge`).
    pub coaches: usize,
    /// d — coach length, m: coach c starts (c − 1)·d behind coach 1 (unused for one coach).
    pub coach_length: f64,
}

impl Default for SystemSetup {
    /// 200 km/h, the leading wheelset 1 m before the span, the default bridge (the bridge
    /// FMU's defaults: 25 m, EI = 3.0e10 N·m², μ = 15 000 kg/m, ζ = 0.02, 10 modes) and the
    /// default (seed 001) vehicle.
    fn default() -> Self {
        let s = Params::default().wheelset_positions();
        SystemSetup {
            speed: 200.0 / 3.6,
            x_start: -1.0,
            bridge: BridgeParams::default(),
            wheelbase: s[0] - s[3],
            coaches: 1,
            coach_length: 26.4,
        }
    }
}

impl SystemSetup {
    /// Time at which the last wheelset has left the span, plus 1 s of free vibration.
    pub fn passage_time(&self) -> f64 {
        let train = (self.coaches.max(1) - 1) as f64 * self.coach_length;
        (self.bridge.l + self.wheelbase + train - self.x_start) / self.speed + 1.0
    }

    /// The components: (name in the SSD, FMU inside the archive, its own parameter set), the
    /// coaches first, then the bridge.
    pub fn components(&self) -> Vec<(String, &'static str, String)> {
        if self.coaches <= 1 {
            return COMPONENTS
                .iter()
                .map(|(n, f, v)| (n.to_string(), *f, v.to_string()))
                .collect();
        }
        let mut v: Vec<(String, &'static str, String)> = (1..=self.coaches)
            .map(|c| {
                let name = railvib::bridge::system::vehicle_name(c, self.coaches);
                let ssv = format!("resources/{name}.ssv");
                (name, VEHICLE_FMU_PATH, ssv)
            })
            .collect();
        v.push((
            "bridge".into(),
            "resources/RailBridge.fmu",
            BRIDGE_SSV_PATH.into(),
        ));
        v
    }

    /// The DefaultExperiment's stop time: [`passage_time`](Self::passage_time) rounded up to a
    /// whole number of [`STEP`]s, the way `railvib cosim` rounds its end time (so both run
    /// the same number of steps).
    pub fn stop_time(&self) -> f64 {
        let n = (self.passage_time() / STEP - 1e-9).ceil().max(1.0);
        // n / (1/STEP) rather than n * STEP: the division of two exact integers is the double
        // nearest to the decimal, which `real` then prints short (1.8561, not 1.8561000000000001)
        n / (1.0 / STEP).round()
    }

    /// `(component, name, value)` of every parameter: `name` is the FMU's variable; the value
    /// is written as its XML type (Integer or Real).
    fn parameters(&self) -> Vec<(String, &'static str, Value)> {
        let n = self.coaches.max(1);
        let mut v = Vec::new();
        for c in 1..=n {
            let name = railvib::bridge::system::vehicle_name(c, n);
            let x = self.x_start - (c - 1) as f64 * self.coach_length;
            v.push((name.clone(), "track_model", Value::Integer(5)));
            v.push((name.clone(), "speed", Value::Real(self.speed)));
            v.push((name, "x_start", Value::Real(x)));
        }
        let b = |n: &'static str, x| ("bridge".to_string(), n, x);
        v.push(b("L", Value::Real(self.bridge.l)));
        v.push(b("EI", Value::Real(self.bridge.ei)));
        v.push(b("mu", Value::Real(self.bridge.mu)));
        v.push(b("zeta", Value::Real(self.bridge.zeta)));
        v.push(b(
            "n_modes",
            Value::Integer(i32::try_from(self.bridge.n_modes).unwrap_or(i32::MAX)),
        ));
        if n > 1 {
            v.push(b("n_loads", Value::Integer(4 * n as i32)));
        }
        v
    }
}

#[derive(Debug, Clone, Copy)]
pub(crate) enum Value {
    Real(f64),
    Integer(i32),
}

/// One connector: name, kind, type element.
pub(crate) struct Conn {
    pub(crate) name: String,
    pub(crate) kind: &'static str,
    ty: Ty,
}

#[derive(Clone, Copy)]
pub(crate) enum Ty {
    Real(&'static str),
    Integer,
    Boolean,
}

pub(crate) fn conn(name: impl Into<String>, kind: &'static str, ty: Ty) -> Conn {
    Conn {
        name: name.into(),
        kind,
        ty,
    }
}

pub(crate) fn indexed<'a>(
    base: &'a str,
    kind: &'static str,
    ty: Ty,
) -> impl Iterator<Item = Conn> + 'a {
    indexed_n(base, kind, ty, 4)
}

fn indexed_n<'a>(
    base: &'a str,
    kind: &'static str,
    ty: Ty,
    n: usize,
) -> impl Iterator<Item = Conn> + 'a {
    (1..=n).map(move |j| conn(format!("{base}[{j}]"), kind, ty))
}

pub(crate) fn vehicle_connectors() -> Vec<Conn> {
    let mut c: Vec<Conn> = indexed("rail_z", "input", Ty::Real("m")).collect();
    c.extend(indexed("wheel_load", "output", Ty::Real("N")));
    c.extend(indexed("x_wheelset", "output", Ty::Real("m")));
    c.extend(indexed("contact_lost", "output", Ty::Boolean));
    for a in ["acc_centre", "acc_bogie1", "acc_bogie2"] {
        c.push(conn(a, "output", Ty::Real("m/s2")));
    }
    c.push(conn("track_model", "parameter", Ty::Integer));
    c.push(conn("speed", "parameter", Ty::Real("m/s")));
    c.push(conn("x_start", "parameter", Ty::Real("m")));
    c
}

/// The bridge's connectors for `coaches` coaches: 4N loads (and `n_loads` for a train).
fn bridge_connectors(coaches: usize) -> Vec<Conn> {
    let n = 4 * coaches.max(1);
    let mut c: Vec<Conn> = indexed_n("force", "input", Ty::Real("N"), n).collect();
    c.extend(indexed_n("x_load", "input", Ty::Real("m"), n));
    c.extend(indexed_n("rail_z", "output", Ty::Real("m"), n));
    c.push(conn("z_midspan", "output", Ty::Real("m")));
    c.push(conn("acc_midspan", "output", Ty::Real("m/s2")));
    c.push(conn("L", "parameter", Ty::Real("m")));
    c.push(conn("EI", "parameter", Ty::Real("N.m2")));
    c.push(conn("mu", "parameter", Ty::Real("kg/m")));
    c.push(conn("zeta", "parameter", Ty::Real("1")));
    c.push(conn("n_modes", "parameter", Ty::Integer));
    if coaches > 1 {
        c.push(conn("n_loads", "parameter", Ty::Integer));
    }
    c
}

/// The connections of the coupled system: (start element, connector, end element, connector).
#[cfg(test)]
pub fn connections() -> Vec<(String, String, String, String)> {
    train_connections(1)
}

/// The connections of a train of `coaches` coaches on the bridge.
pub fn train_connections(coaches: usize) -> Vec<(String, String, String, String)> {
    railvib::bridge::system::train_connections(coaches.max(1))
        .into_iter()
        .map(|l| (l.from.0, l.from.1, l.to.0, l.to.1))
        .collect()
}

/// Units used by the connectors: name and SI base-unit exponents (kg, m, s).
const UNITS: &[(&str, i32, i32, i32)] = &[
    ("m", 0, 1, 0),
    ("m/s", 0, 1, -1),
    ("m/s2", 0, 1, -2),
    ("N", 1, 1, -2),
    ("N.m2", 1, 3, -2),
    ("kg/m", 1, -1, 0),
];

pub(crate) const NS: &str =
    "xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
xmlns:oms=\"https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd\"";

pub(crate) fn parameter_bindings(o: &mut String, indent: &str, source: &str) {
    let _ = writeln!(
        o,
        "{indent}<ssd:ParameterBindings>\n{indent}  <ssd:ParameterBinding \
         type=\"application/x-ssp-parameter-set\" source=\"{source}\"/>\n\
         {indent}</ssd:ParameterBindings>"
    );
}

pub(crate) fn component(o: &mut String, name: &str, source: &str, ssv: &str, connectors: &[Conn]) {
    let _ = writeln!(
        o,
        "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" \
         source=\"{source}\">\n        <ssd:Connectors>"
    );
    for c in connectors {
        let ty = match c.ty {
            // dimensionless reals carry no unit (there is no unit "1" in the SSD's Units)
            Ty::Real("1") => "<ssc:Real/>".to_string(),
            Ty::Real(u) => format!("<ssc:Real unit=\"{}\"/>", escape(u)),
            Ty::Integer => "<ssc:Integer/>".into(),
            Ty::Boolean => "<ssc:Boolean/>".into(),
        };
        let _ = writeln!(
            o,
            "          <ssd:Connector name=\"{}\" kind=\"{}\">{ty}</ssd:Connector>",
            escape(&c.name),
            c.kind
        );
    }
    let _ = writeln!(o, "        </ssd:Connectors>");
    // after the Connectors (and an ElementGeometry, if there were one): the schema's order
    parameter_bindings(o, "        ", ssv);
    let _ = writeln!(o, "      </ssd:Component>");
}

/// `SystemStructure.ssd` (SSP 1.0).
pub fn system_structure_ssd(setup: &SystemSetup) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        o,
        "<ssd:SystemStructureDescription {NS} version=\"1.0\" name=\"{SYSTEM_NAME}\" \
         generationTool=\"railvib fmu-build\">"
    );
    // SSP 1.0 has no master settings: the advice on the step goes into a comment (which must
    // not contain two hyphens in a row).
    let _ = writeln!(
        o,
        "  <!-- Railway vehicle (track_model 5, external track) on a simply supported bridge \
         span. Parameters: {VEHICLE_SSV_PATH} and {BRIDGE_SSV_PATH}, bound on each component \
         (the FMUs' own names), and the same values in {SSV_PATH}, bound on the system \
         (names prefixed with the component, for fmpy's simulate_ssp parameter_set). \
         Communication step: the stiff wheel-rail contact (k_H) turns a rail_z that is wrong \
         over a step into an error force that damps the bridge negatively. Recommended: \
         Gauss-Seidel with the BRIDGE stepped first and linear input extrapolation \
         (fmi2SetRealInputDerivatives) at h = 1 ms: 0.26 % error in z_midspan and 0.41 % in \
         acc_centre against the monolithic reference; Jacobi with linear extrapolation needs \
         h <= 0.5 ms (0.41 % / 0.68 %). Held inputs (what the masters of fmpy, libcosim and \
         ecos do) need h = 0.1 ms (9.8 % / 18 %) down to 12.5 us (1 % / 1.9 %); the \
         DefaultExperiment is a whole number of 0.1 ms steps (railvib cosim, docs/coupling.md). -->"
    );
    let _ = writeln!(
        o,
        "  <ssd:System name=\"{SYSTEM_NAME}\" description=\"vehicle–bridge interaction: \
         wheel loads and positions to the bridge, rail displacement back to the vehicle\">"
    );
    parameter_bindings(&mut o, "    ", SSV_PATH);
    let _ = writeln!(o, "    <ssd:Elements>");
    for (name, source, ssv) in setup.components() {
        let connectors = if name == "bridge" {
            bridge_connectors(setup.coaches)
        } else {
            vehicle_connectors()
        };
        component(&mut o, &name, source, &ssv, &connectors);
    }
    let _ = writeln!(o, "    </ssd:Elements>");
    connections_xml(&mut o, &train_connections(setup.coaches));
    system_tail(&mut o, TOOL_STEP, setup.stop_time());
    o
}

/// An SSD's `<ssd:Connections>`: (start element, connector, end element, connector) each.
pub(crate) fn connections_xml(o: &mut String, conns: &[(String, String, String, String)]) {
    let _ = writeln!(o, "    <ssd:Connections>");
    for (se, sc, ee, ec) in conns {
        let _ = writeln!(
            o,
            "      <ssd:Connection startElement=\"{se}\" startConnector=\"{}\" \
             endElement=\"{ee}\" endConnector=\"{}\"/>",
            escape(sc),
            escape(ec)
        );
    }
    let _ = writeln!(o, "    </ssd:Connections>");
}

/// The end of an SSD after its connections: OMSimulator's step annotation, the units, the
/// DefaultExperiment.
pub(crate) fn system_tail(o: &mut String, tool_step: f64, stop_time: f64) {
    // SSP 1.0 has no attribute for the communication step: OMSimulator reads it from its own
    // annotation on the system (and stops without one), so the step of the DefaultExperiment
    // goes there.
    let _ = writeln!(
        o,
        "    <ssd:Annotations>\n      <ssc:Annotation type=\"org.openmodelica\">\n        \
         <oms:Annotations>\n          <oms:SimulationInformation>\n            \
         <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{}\" \
         absoluteTolerance=\"0.0001\" relativeTolerance=\"0.0001\"/>\n          \
         </oms:SimulationInformation>\n        </oms:Annotations>\n      </ssc:Annotation>\n    \
         </ssd:Annotations>",
        real(tool_step)
    );
    let _ = writeln!(o, "  </ssd:System>\n  <ssd:Units>");
    for (name, kg, m, s) in UNITS {
        let mut attrs = String::new();
        for (k, v) in [("kg", kg), ("m", m), ("s", s)] {
            if *v != 0 {
                let _ = write!(attrs, " {k}=\"{v}\"");
            }
        }
        let _ = writeln!(
            o,
            "    <ssc:Unit name=\"{}\"><ssc:BaseUnit{attrs}/></ssc:Unit>",
            escape(name)
        );
    }
    let _ = writeln!(
        o,
        "  </ssd:Units>\n  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"{}\"/>\n\
         </ssd:SystemStructureDescription>",
        real(stop_time)
    );
}

/// `resources/parameters.ssv` (SSP 1.0 parameter set, bound on the system): every parameter,
/// named `component.variable`.
pub fn parameters_ssv(setup: &SystemSetup) -> String {
    let params = setup.parameters();
    let named = params
        .iter()
        .map(|(c, n, v)| (format!("{c}.{n}"), *v))
        .collect::<Vec<_>>();
    parameter_set(SYSTEM_NAME, &named)
}

/// `resources/<component>.ssv` (SSP 1.0 parameter set, bound on that component): its
/// parameters under the FMU's variable names.
pub fn component_ssv(setup: &SystemSetup, component: &str) -> String {
    let named = setup
        .parameters()
        .into_iter()
        .filter(|(c, _, _)| c == component)
        .map(|(_, n, v)| (n.to_string(), v))
        .collect::<Vec<_>>();
    parameter_set(component, &named)
}

pub(crate) fn parameter_set(set_name: &str, params: &[(String, Value)]) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        o,
        "<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         version=\"1.0\" name=\"{}\">\n  <ssv:Parameters>",
        escape(set_name)
    );
    for (name, v) in params {
        let value = match *v {
            Value::Real(x) => format!("<ssv:Real value=\"{}\"/>", real(x)),
            Value::Integer(i) => format!("<ssv:Integer value=\"{i}\"/>"),
        };
        let _ = writeln!(
            o,
            "    <ssv:Parameter name=\"{}\">{value}</ssv:Parameter>",
            escape(name)
        );
    }
    let _ = writeln!(o, "  </ssv:Parameters>\n</ssv:ParameterSet>");
    o
}

/// Writes the `.ssp` archive to `out` from the two built FMUs (fixed timestamps, so the
/// archive is reproducible). Fails on non-finite parameters or unreadable FMUs.
pub fn write_ssp(
    out: &Path,
    vehicle_fmu: &Path,
    bridge_fmu: &Path,
    setup: &SystemSetup,
) -> Result<(), String> {
    for (comp, name, v) in setup.parameters() {
        if let Value::Real(x) = v {
            if !x.is_finite() {
                return Err(format!(
                    "parameter {comp}.{name} = {x} is not a finite number"
                ));
            }
        }
    }
    if !(setup.passage_time().is_finite() && setup.speed > 0.0) {
        return Err(format!("speed {} must be positive", setup.speed));
    }
    setup
        .bridge
        .validate()
        .map_err(|e| format!("bridge parameters: {e}"))?;
    let read = |p: &Path| fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()));
    if !(1..=railvib::bridge::system::MAX_COSIM_COACHES).contains(&setup.coaches) {
        return Err(format!(
            "coaches = {}: the bridge FMU carries 1 … {} coaches",
            setup.coaches,
            railvib::bridge::system::MAX_COSIM_COACHES
        ));
    }
    if setup.coaches > 1
        && !(setup.coach_length.is_finite() && setup.coach_length > setup.wheelbase)
    {
        return Err(format!(
            "coach length {} m must exceed the wheelset spread {} m",
            setup.coach_length, setup.wheelbase
        ));
    }
    let mut entries: Vec<(String, Vec<u8>, CompressionMethod)> = vec![
        (
            "SystemStructure.ssd".into(),
            system_structure_ssd(setup).into_bytes(),
            CompressionMethod::Deflated,
        ),
        (
            SSV_PATH.into(),
            parameters_ssv(setup).into_bytes(),
            CompressionMethod::Deflated,
        ),
    ];
    for (name, _, ssv) in setup.components() {
        entries.push((
            ssv,
            component_ssv(setup, &name).into_bytes(),
            CompressionMethod::Deflated,
        ));
    }
    entries.extend([
        // FMUs are archives already: stored, not compressed again
        (
            VEHICLE_FMU_PATH.into(),
            read(vehicle_fmu)?,
            CompressionMethod::Stored,
        ),
        (
            "resources/RailBridge.fmu".into(),
            read(bridge_fmu)?,
            CompressionMethod::Stored,
        ),
    ]);
    write_archive(out, entries)
}

/// Writes an `.ssp` archive of `entries` (name, bytes, compression) with fixed timestamps.
pub(crate) fn write_archive(
    out: &Path,
    entries: Vec<(String, Vec<u8>, CompressionMethod)>,
) -> Result<(), String> {
    if let Some(dir) = out.parent() {
        fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let zip_err = |e: zip::result::ZipError| format!("cannot write {}: {e}", out.display());
    let file =
        fs::File::create(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut zip = ZipWriter::new(file);
    let base = SimpleFileOptions::default()
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    zip.add_directory("resources/", base.unix_permissions(0o755))
        .map_err(zip_err)?;
    for (name, bytes, method) in entries {
        zip.start_file(name, base.compression_method(method))
            .map_err(zip_err)?;
        zip.write_all(&bytes)
            .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    }
    zip.finish().map_err(zip_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_input_is_connected_once_and_every_connection_has_connectors() {
        // fmpy's simulate_ssp needs a connection for every input connector.
        let v = vehicle_connectors();
        let b = bridge_connectors(1);
        let conns = connections();
        for (comp, list) in [("vehicle", &v), ("bridge", &b)] {
            for c in list.iter().filter(|c| c.kind == "input") {
                let n = conns
                    .iter()
                    .filter(|(_, _, ee, ec)| *ee == comp && *ec == c.name)
                    .count();
                assert_eq!(n, 1, "{comp}.{}", c.name);
            }
        }
        for (se, sc, ee, ec) in &conns {
            let find = |e: &str, n: &str, kind: &str| {
                let list = if e == "vehicle" { &v } else { &b };
                list.iter().any(|c| c.name == n && c.kind == kind)
            };
            assert!(find(se, sc, "output"), "{se}.{sc}");
            assert!(find(ee, ec, "input"), "{ee}.{ec}");
        }
        assert_eq!(conns.len(), 12);
    }

    #[test]
    fn documents_name_what_they_bind() {
        let s = SystemSetup::default();
        let ssd = system_structure_ssd(&s);
        assert!(ssd.contains("source=\"resources/parameters.ssv\""));
        assert!(ssd.contains("<ssd:Component name=\"vehicle\""));
        assert!(ssd.contains("startConnector=\"rail_z[3]\""));
        let ssv = parameters_ssv(&s);
        assert!(ssv.contains("name=\"vehicle.track_model\"><ssv:Integer value=\"5\"/>"));
        assert!(ssv.contains("name=\"vehicle.speed\"><ssv:Real value=\"55.55555555555556\"/>"));
        assert!(ssv.contains("name=\"bridge.EI\"><ssv:Real value=\"3e10\"/>"));
        assert_eq!(ssv.matches("<ssv:Parameter ").count(), 8);
        // 25 m span + 21.56 m wheelbase + 1 m run-in at 200 km/h, then 1 s
        assert!((s.passage_time() - (47.56 / (200.0 / 3.6) + 1.0)).abs() < 1e-12);
    }

    #[test]
    fn each_component_binds_its_own_set_after_its_connectors() {
        let s = SystemSetup::default();
        let ssd = system_structure_ssd(&s);
        for (name, _, ssv) in COMPONENTS {
            let start = ssd
                .find(&format!("<ssd:Component name=\"{name}\""))
                .unwrap();
            let body = &ssd[start..start + ssd[start..].find("</ssd:Component>").unwrap()];
            let binding = format!(
                "<ssd:ParameterBinding type=\"application/x-ssp-parameter-set\" \
                 source=\"{ssv}\"/>"
            );
            let at = body.find(&binding).expect(name);
            assert!(body.find("</ssd:Connectors>").unwrap() < at, "{name}");
            assert_eq!(body.matches("<ssd:ParameterBinding ").count(), 1, "{name}");
        }
        // the system-level set is bound on the system, before its elements
        let sys = ssd.find("<ssd:System ").unwrap();
        let at = ssd.find(&format!("source=\"{SSV_PATH}\"")).unwrap();
        assert!(sys < at && at < ssd.find("<ssd:Elements>").unwrap());
        assert_eq!(ssd.matches("<ssd:ParameterBindings>").count(), 3);

        let v = component_ssv(&s, "vehicle");
        assert!(v.contains("name=\"track_model\"><ssv:Integer value=\"5\"/>"));
        assert!(v.contains("name=\"speed\"><ssv:Real value=\"55.55555555555556\"/>"));
        assert!(v.contains("name=\"x_start\"><ssv:Real value=\"-1\"/>"));
        assert_eq!(v.matches("<ssv:Parameter ").count(), 3);
        let b = component_ssv(&s, "bridge");
        for (n, x) in [
            ("L", "<ssv:Real value=\"25\"/>"),
            ("EI", "<ssv:Real value=\"3e10\"/>"),
            ("mu", "<ssv:Real value=\"15000\"/>"),
            ("zeta", "<ssv:Real value=\"0.02\"/>"),
            ("n_modes", "<ssv:Integer value=\"10\"/>"),
        ] {
            assert!(b.contains(&format!("name=\"{n}\">{x}")), "{n}");
        }
        assert_eq!(b.matches("<ssv:Parameter ").count(), 5);
        // the sets' names are the FMU's variables: no component prefix, and every one is a
        // parameter connector of that component
        for (comp, list, text) in [
            ("vehicle", vehicle_connectors(), &v),
            ("bridge", bridge_connectors(1), &b),
        ] {
            assert!(!text.contains(&format!("\"{comp}.")), "{comp}");
            for (c, n, _) in s.parameters() {
                if c == comp {
                    assert!(
                        list.iter().any(|k| k.name == n && k.kind == "parameter"),
                        "{c}.{n}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_comment_recommends_bridge_first_and_is_a_valid_xml_comment() {
        let ssd = system_structure_ssd(&SystemSetup::default());
        let start = ssd.find("<!--").unwrap() + 4;
        let end = ssd.find("-->").unwrap();
        let comment = &ssd[start..end];
        assert!(!comment.contains("--"));
        assert!(comment.contains("BRIDGE stepped first"));
        for x in [
            "1 ms", "0.26 %", "0.41 %", "0.5 ms", "0.68 %", "9.8 %", "18 %", "12.5 us",
        ] {
            assert!(comment.contains(x), "{x}");
        }
    }

    #[test]
    fn the_stop_time_is_a_whole_number_of_steps() {
        let s = SystemSetup::default();
        // 1.85608 s rounded up to 0.1 ms steps, as `railvib cosim` does (18 561 steps)
        assert_eq!(s.stop_time(), 1.8561);
        assert!(system_structure_ssd(&s)
            .contains("<ssd:DefaultExperiment startTime=\"0\" stopTime=\"1.8561\"/>"));
        // The step where OMSimulator reads it (it stops without one).
        assert!(system_structure_ssd(&s)
            .contains("<oms:FixedStepMaster description=\"oms-ma\" stepSize=\"5e-5\""));
        for kmh in [80.0, 160.0, 200.0, 250.0, 320.0, 400.0] {
            let s = SystemSetup {
                speed: kmh / 3.6,
                ..Default::default()
            };
            let n = s.stop_time() / STEP;
            assert!((n - n.round()).abs() < 1e-6, "{kmh}: {n}");
            assert!(s.stop_time() >= s.passage_time() - 1e-12, "{kmh}");
            assert!(s.stop_time() < s.passage_time() + STEP, "{kmh}");
            // railvib cosim's rounding gives the same number of steps
            let rv = (s.passage_time() / STEP - 1e-9).ceil();
            assert_eq!(n.round(), rv, "{kmh}");
        }
    }

    #[test]
    fn the_archive_holds_the_six_entries() {
        let dir = std::env::temp_dir().join(format!("ssp-test-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let (v, b) = (dir.join("v.fmu"), dir.join("b.fmu"));
        fs::write(&v, b"vehicle").unwrap();
        fs::write(&b, b"bridge").unwrap();
        let out = dir.join("x.ssp");
        write_ssp(&out, &v, &b, &SystemSetup::default()).unwrap();
        let bytes = fs::read(&out).unwrap();
        for name in [
            "SystemStructure.ssd",
            SSV_PATH,
            VEHICLE_SSV_PATH,
            BRIDGE_SSV_PATH,
            "resources/RailVehicle.fmu",
            "resources/RailBridge.fmu",
        ] {
            let found = bytes.windows(name.len()).any(|w| w == name.as_bytes());
            assert!(found, "{name}");
        }
        let bad = SystemSetup {
            speed: f64::NAN,
            ..Default::default()
        };
        assert!(write_ssp(&out, &v, &b, &bad).is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    /// A three-coach system: every input of every component driven once, coach c at
    /// x_start − (c − 1)·d, the bridge with n_loads = 12, its loads 9–12 from vehicle3.
    #[test]
    fn a_train_has_one_vehicle_per_coach_on_one_bridge() {
        let s = SystemSetup {
            coaches: 3,
            ..Default::default()
        };
        let comps = s.components();
        let names: Vec<&str> = comps.iter().map(|c| c.0.as_str()).collect();
        assert_eq!(names, ["vehicle1", "vehicle2", "vehicle3", "bridge"]);
        let conns = train_connections(3);
        assert_eq!(conns.len(), 36);
        let b = bridge_connectors(3);
        let v = vehicle_connectors();
        for (comp, _, _) in &comps {
            let list = if comp == "bridge" { &b } else { &v };
            for c in list.iter().filter(|c| c.kind == "input") {
                let n = conns
                    .iter()
                    .filter(|(_, _, ee, ec)| ee == comp && *ec == c.name)
                    .count();
                assert_eq!(n, 1, "{comp}.{}", c.name);
            }
        }
        assert!(conns.contains(&(
            "vehicle3".into(),
            "wheel_load[1]".into(),
            "bridge".into(),
            "force[9]".into()
        )));
        let ssd = system_structure_ssd(&s);
        assert!(ssd.contains("source=\"resources/vehicle2.ssv\""));
        let v3 = component_ssv(&s, "vehicle3");
        // −1 − 2·26.4
        assert!(
            v3.contains("name=\"x_start\"><ssv:Real value=\"-53.8\"/>"),
            "{v3}"
        );
        let br = component_ssv(&s, "bridge");
        assert!(
            br.contains("name=\"n_loads\"><ssv:Integer value=\"12\"/>"),
            "{br}"
        );
        // the train is 2d longer than the coach
        let one = SystemSetup::default().passage_time();
        assert!((s.passage_time() - one - 2.0 * 26.4 / s.speed).abs() < 1e-12);
        let bad = SystemSetup {
            coaches: 17,
            ..Default::default()
        };
        let dir = std::env::temp_dir();
        assert!(write_ssp(&dir.join("never.ssp"), &dir, &dir, &bad).is_err());
    }
}
