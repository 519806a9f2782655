//! `target/fmu/VehicleTrack.ssp` and `target/fmu/VehicleTrackBridge.ssp` as SSP 1.0 packages,
//! laid out as [`super::ssp`]'s VehicleBridge.ssp: `SystemStructure.ssd` with the components
//! `vehicle` and `track` (or `bridge`); each component's parameter set bound on it
//! (`resources/vehicle.ssv`, `resources/track.ssv` or `resources/bridge.ssv`) and the same
//! values bound on the system (`resources/parameters.ssv`, prefixed names); the two FMUs under
//! `resources/`.
//!
//! * VehicleTrack.ssp: the vehicle (RailVehicle.fmu, `track_model = 5`) on the plain line
//!   (RailTrack.fmu), coupled at the contact: `vehicle.wheel_load[j] → track.force[j]`,
//!   `vehicle.x_wheelset[j] → track.x_load[j]`, `track.rail_z[j] → vehicle.rail_z[j]`; the
//!   contact on the rail's local mass needs a 10-µs step (docs/track.md).
//! * VehicleTrackBridge.ssp: the vehicle on the rigid track (`track_model = 1`) over the
//!   bridge, whose ballasted track carries the wheelsets (RailBridgeTrack.fmu: RailBridge with
//!   `track_layer = 2` by default, bound here all the same),
//!   coupled at the primary suspension: `vehicle.wheel_load[j] → bridge.force[j]`,
//!   `vehicle.x_wheelset[j] → bridge.x_load[j]`, `bridge.wheel_z[j] → vehicle.eta[j]`,
//!   `bridge.wheel_zdot[j] → vehicle.eta_rate[j]`; a 1-ms step.
//!
//! The parameter sets also give the **start values of the coupled inputs** so that the system
//! starts in its coupled static equilibrium: the track's `force[j]` and `x_load[j]` are the
//! vehicle's static wheel loads at their starting positions, the vehicle's `rail_z[j]` (or
//! `eta[j]`) the static deflection of the rail under them (computed here with the library's
//! track model, on the span: [`railvib::bridge::track_on_span`]).

use super::ssp::{
    component, conn, connections_xml, indexed, parameter_bindings, parameter_set, system_tail,
    vehicle_connectors, write_archive, Conn, Ty, Value, NS,
};
use railvib::bridge::track_on_span::TrackOnSpan;
use railvib::bridge::BridgeParams;
use railvib::model::{Model, TrackModel, G};
use railvib::params::Params;
use railvib::track::{MovingLoadStepper, Track, TrackParams};
use std::fmt::Write as _;
use std::fs;
use std::path::Path;
use zip::CompressionMethod;

/// What the track lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Under {
    /// The ground: RailTrack.fmu, the plain line (`VehicleTrack.ssp`).
    Ground,
    /// The default bridge span and its approaches: RailBridgeTrack.fmu, `track_layer = 2`
    /// (`VehicleTrackBridge.ssp`).
    Bridge,
}

impl Under {
    /// Name of the SSD's system and of the system-level parameter set.
    pub fn system_name(self) -> &'static str {
        match self {
            Under::Ground => "VehicleTrack",
            Under::Bridge => "VehicleTrackBridge",
        }
    }

    /// The component the vehicle runs on, and its FMU.
    fn component(self) -> (&'static str, &'static str) {
        match self {
            Under::Ground => ("track", "RailTrack.fmu"),
            Under::Bridge => ("bridge", "RailBridgeTrack.fmu"),
        }
    }

    /// The communication step: OMSimulator's FixedStepMaster step (the DefaultExperiment's
    /// stop time is a whole number of them): [`STEP`] at the contact, [`BRIDGE_STEP`] at the
    /// primary suspension.
    pub fn step(self) -> f64 {
        match self {
            Under::Ground => STEP,
            Under::Bridge => BRIDGE_STEP,
        }
    }
}
/// The communication step coupled at the contact (VehicleTrack.ssp).
pub const STEP: f64 = 1e-5;
/// The communication step coupled at the primary suspension (VehicleTrackBridge.ssp).
pub const BRIDGE_STEP: f64 = 1e-3;
/// RailBridge's internal step `h_max` in VehicleTrackBridge.ssp: the wheel loads within 1 % of
/// the monolithic model's (docs/track.md).
pub const BRIDGE_H_MAX: f64 = 1e-5;

/// The coupled static equilibrium of the four wheelsets: static wheel loads (N), positions
/// (m), rail displacements under them (m, up).
pub struct Equilibrium {
    /// Q₀ⱼ.
    pub loads: [f64; 4],
    /// xⱼ at t = 0.
    pub x: [f64; 4],
    /// The rail's static displacement under each.
    pub rail_z: [f64; 4],
}

/// The passage the SSP describes.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackSetup {
    /// What the track lies on.
    pub under: Under,
    /// Vehicle speed, m/s.
    pub speed: f64,
    /// Position of the leading wheelset at t = 0, m from the track's left end (on the bridge:
    /// from the left abutment).
    pub x_start: f64,
    /// Simulated time, s.
    pub t_end: f64,
    /// The `track` preset (1 UIC60, 2 TTB-2D).
    pub track: i32,
    /// RailTrack's `length`, or on the bridge RailBridge's `approach` (the track beyond each
    /// abutment), m.
    pub length: f64,
}

impl Default for TrackSetup {
    /// 200 km/h over the default 100-m UIC60 track, from 30 m for 0.5 s (the leading wheelset
    /// ends 57.8 m from the left end, the last 22 m from the right one).
    fn default() -> Self {
        TrackSetup {
            under: Under::Ground,
            speed: 200.0 / 3.6,
            x_start: 30.0,
            t_end: 0.5,
            track: 1,
            length: 100.0,
        }
    }
}

impl TrackSetup {
    /// A coach at 200 km/h over the default 25-m span on the UIC60 track, 60 m of it beyond
    /// each abutment: from the leading wheelset 12 m before the span (the last one 32 m, so
    /// 28 m of track behind it) for 1 s (the leading wheelset ends 43.6 m from the left
    /// abutment, 41 m from the track's end; the last one has crossed the span).
    pub fn on_bridge() -> Self {
        TrackSetup {
            under: Under::Bridge,
            speed: 200.0 / 3.6,
            x_start: -12.0,
            t_end: 1.0,
            track: 1,
            length: 60.0,
        }
    }
}

impl TrackSetup {
    /// The track as RailTrack builds it from these parameters (its default mesh).
    pub fn track_params(&self) -> TrackParams {
        let base = if self.track == 2 {
            TrackParams::ttb2d_zhai()
        } else {
            TrackParams::uic60_zhai().both_rails()
        };
        TrackParams {
            length: self.length,
            elements_per_bay: 4,
            ..base
        }
    }

    /// The coupled static equilibrium: the static wheel loads, the wheelsets' starting
    /// positions, the static rail displacement under each.
    pub fn equilibrium(&self) -> Result<Equilibrium, String> {
        let p = Params::default();
        let model = match self.under {
            Under::Ground => TrackModel::External,
            Under::Bridge => TrackModel::Rigid,
        };
        let q0 = Model::build(&p, model)
            .map_err(|e| e.to_string())?
            .static_wheel_loads(G);
        let s = p.wheelset_positions();
        let x: [f64; 4] = std::array::from_fn(|j| self.x_start - (s[0] - s[j]));
        let loads: Vec<(f64, f64)> = (0..4).map(|j| (x[j], q0[j])).collect();
        let rail_z: Vec<f64> = match self.under {
            Under::Ground => {
                let track = Track::new(&self.track_params()).map_err(|e| e.to_string())?;
                let st = MovingLoadStepper::new(&track, STEP, &loads).map_err(|e| e.to_string())?;
                x.iter().map(|&xj| track.rail_z(&st.q, xj)).collect()
            }
            Under::Bridge => {
                TrackOnSpan::laid(&BridgeParams::default(), &self.track_params(), self.length)
                    .map_err(|e| e.to_string())?
                    .static_rail_z(&loads)
            }
        };
        Ok(Equilibrium {
            loads: std::array::from_fn(|j| q0[j]),
            x,
            rail_z: std::array::from_fn(|j| rail_z[j]),
        })
    }

    /// The stop time, a whole number of steps ([`Under::step`]).
    pub fn stop_time(&self) -> f64 {
        let step = self.under.step();
        let n = (self.t_end / step - 1e-9).ceil().max(1.0);
        n / (1.0 / step).round()
    }

    fn parameters(&self) -> Result<Vec<(String, String, Value)>, String> {
        let Equilibrium {
            loads: q0,
            x,
            rail_z: z,
        } = self.equilibrium()?;
        let track_model = match self.under {
            Under::Ground => 5,
            Under::Bridge => 1,
        };
        let mut v = vec![
            (
                "vehicle".into(),
                "track_model".into(),
                Value::Integer(track_model),
            ),
            ("vehicle".into(), "speed".into(), Value::Real(self.speed)),
            (
                "vehicle".into(),
                "x_start".into(),
                Value::Real(self.x_start),
            ),
        ];
        let c = self.under.component().0.to_string();
        v.push((c.clone(), "track".into(), Value::Integer(self.track)));
        match self.under {
            Under::Ground => v.push((c.clone(), "length".into(), Value::Real(self.length))),
            Under::Bridge => {
                v.push((c.clone(), "track_layer".into(), Value::Integer(2)));
                v.push((c.clone(), "approach".into(), Value::Real(self.length)));
                v.push((c.clone(), "h_max".into(), Value::Real(BRIDGE_H_MAX)));
            }
        }
        let rail = match self.under {
            Under::Ground => "rail_z",
            Under::Bridge => "eta",
        };
        for j in 0..4 {
            let k = j + 1;
            v.push(("vehicle".into(), format!("{rail}[{k}]"), Value::Real(z[j])));
            v.push((c.clone(), format!("force[{k}]"), Value::Real(q0[j])));
            v.push((c.clone(), format!("x_load[{k}]"), Value::Real(x[j])));
        }
        Ok(v)
    }
}

fn track_connectors(under: Under) -> Vec<Conn> {
    let mut c: Vec<Conn> = indexed("force", "input", Ty::Real("N")).collect();
    c.extend(indexed("x_load", "input", Ty::Real("m")));
    c.extend(indexed("rail_z", "output", Ty::Real("m")));
    c.push(conn("track", "parameter", Ty::Integer));
    match under {
        Under::Ground => c.push(conn("length", "parameter", Ty::Real("m"))),
        Under::Bridge => {
            c.extend(indexed("wheel_z", "output", Ty::Real("m")));
            c.extend(indexed("wheel_zdot", "output", Ty::Real("m/s")));
            c.extend(indexed("wheel_load", "output", Ty::Real("N")));
            c.push(conn("track_layer", "parameter", Ty::Integer));
            c.push(conn("approach", "parameter", Ty::Real("m")));
            c.push(conn("h_max", "parameter", Ty::Real("s")));
            c.push(conn("z_midspan", "output", Ty::Real("m")));
            c.push(conn("acc_midspan", "output", Ty::Real("m/s2")));
        }
    }
    c
}

/// The vehicle's connectors: on the bridge it is on the rigid track, its primary suspension
/// on the wheelsets (`eta`, `eta_rate` inputs) instead of the contact on the rail (`rail_z`).
fn vehicle_side(under: Under) -> Vec<Conn> {
    let mut c = vehicle_connectors();
    if under == Under::Bridge {
        c.retain(|c| !c.name.starts_with("rail_z"));
        c.extend(indexed("eta", "input", Ty::Real("m")));
        c.extend(indexed("eta_rate", "input", Ty::Real("m/s")));
    }
    c
}

/// The connections: (start element, connector, end element, connector).
pub fn connections(under: Under) -> Vec<(String, String, String, String)> {
    let t = under.component().0;
    (1..=4)
        .flat_map(|j| {
            let back = match under {
                Under::Ground => {
                    vec![(t, format!("rail_z[{j}]"), "vehicle", format!("rail_z[{j}]"))]
                }
                Under::Bridge => vec![
                    (t, format!("wheel_z[{j}]"), "vehicle", format!("eta[{j}]")),
                    (
                        t,
                        format!("wheel_zdot[{j}]"),
                        "vehicle",
                        format!("eta_rate[{j}]"),
                    ),
                ],
            };
            [
                (
                    "vehicle",
                    format!("wheel_load[{j}]"),
                    t,
                    format!("force[{j}]"),
                ),
                (
                    "vehicle",
                    format!("x_wheelset[{j}]"),
                    t,
                    format!("x_load[{j}]"),
                ),
            ]
            .into_iter()
            .chain(back)
        })
        .map(|(a, b, c, d)| (a.to_string(), b, c.to_string(), d))
        .collect()
}

/// `SystemStructure.ssd`.
pub fn system_structure_ssd(setup: &TrackSetup) -> String {
    let name = setup.under.system_name();
    let (comp, fmu) = setup.under.component();
    let (what, system, coupling) = match setup.under {
        Under::Ground => (
            "Railway vehicle (track_model 5, external track) on the plain line (RailTrack: \
             rail on pads, sleepers, ballast and subgrade)",
            "vehicle-track interaction: wheel loads and positions to the track, rail \
             displacement back to the vehicle",
            "Communication step 10 us: the contact spring on the rail's local mass diverges at \
             50 us and above; at 10 us a Jacobi master with exact input derivatives gives the \
             wheel loads within 1 % of the monolithic model's dynamic peak (docs/track.md).",
        ),
        Under::Bridge => (
            "Railway vehicle on the rigid track (track_model 1) over the bridge, whose ballasted \
             track carries its wheelsets (RailBridgeTrack, track_layer 2: the wheelsets on the \
             rail, on pads, sleepers and ballast, on the deck and on both approaches)",
            "vehicle-track-bridge interaction at the primary suspension: the pushes on the \
             wheelsets and their positions to the bridge, the wheelsets' displacement and rate \
             back to the vehicle; the wheel-rail forces are the bridge's wheel_load",
            "Communication step 1 ms (the bogie on its primary suspension is the delayed \
             coupling), the bridge's internal step 10 us: the wheel loads within 1 % of the \
             monolithic model's dynamic peak (docs/track.md).",
        ),
    };
    let mut o = String::new();
    let _ = writeln!(o, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        o,
        "<ssd:SystemStructureDescription {NS} version=\"1.0\" name=\"{name}\" \
         generationTool=\"railvib fmu-build\">"
    );
    let _ = writeln!(
        o,
        "  <!-- {what}. Parameters: resources/vehicle.ssv and resources/{comp}.ssv, bound on \
         each component, and the same values in resources/parameters.ssv, bound on the \
         system. They include the start values of the coupled inputs (the coupled static \
         equilibrium). {coupling} -->"
    );
    let _ = writeln!(o, "  <ssd:System name=\"{name}\" description=\"{system}\">");
    parameter_bindings(&mut o, "    ", super::ssp::SSV_PATH);
    let _ = writeln!(o, "    <ssd:Elements>");
    component(
        &mut o,
        "vehicle",
        "resources/RailVehicle.fmu",
        super::ssp::VEHICLE_SSV_PATH,
        &vehicle_side(setup.under),
    );
    component(
        &mut o,
        comp,
        &format!("resources/{fmu}"),
        &format!("resources/{comp}.ssv"),
        &track_connectors(setup.under),
    );
    let _ = writeln!(o, "    </ssd:Elements>");
    connections_xml(&mut o, &connections(setup.under));
    system_tail(&mut o, setup.under.step(), setup.stop_time());
    o
}

/// Writes the archive from the two built FMUs (`track_fmu`: RailTrack's or RailBridgeTrack's, as
/// `setup.under` says).
pub fn write_ssp(
    out: &Path,
    vehicle_fmu: &Path,
    track_fmu: &Path,
    setup: &TrackSetup,
) -> Result<(), String> {
    let (comp, fmu) = setup.under.component();
    if !(setup.speed > 0.0 && setup.t_end > 0.0 && setup.speed.is_finite()) {
        return Err(format!(
            "speed {} and t_end {} must be positive",
            setup.speed, setup.t_end
        ));
    }
    let params = setup.parameters()?;
    let read = |p: &Path| fs::read(p).map_err(|e| format!("cannot read {}: {e}", p.display()));
    let set = |comp: Option<&str>| -> String {
        let named: Vec<(String, Value)> = params
            .iter()
            .filter(|(c, _, _)| comp.is_none_or(|k| k == c))
            .map(|(c, n, v)| match comp {
                Some(_) => (n.clone(), *v),
                None => (format!("{c}.{n}"), *v),
            })
            .collect();
        parameter_set(comp.unwrap_or(setup.under.system_name()), &named)
    };
    let entries = vec![
        (
            "SystemStructure.ssd".into(),
            system_structure_ssd(setup).into_bytes(),
            CompressionMethod::Deflated,
        ),
        (
            super::ssp::SSV_PATH.into(),
            set(None).into_bytes(),
            CompressionMethod::Deflated,
        ),
        (
            super::ssp::VEHICLE_SSV_PATH.into(),
            set(Some("vehicle")).into_bytes(),
            CompressionMethod::Deflated,
        ),
        (
            format!("resources/{comp}.ssv"),
            set(Some(comp)).into_bytes(),
            CompressionMethod::Deflated,
        ),
        (
            "resources/RailVehicle.fmu".into(),
            read(vehicle_fmu)?,
            CompressionMethod::Stored,
        ),
        (
            format!("resources/{fmu}"),
            read(track_fmu)?,
            CompressionMethod::Stored,
        ),
    ];
    write_archive(out, entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_input_is_connected_once_and_the_start_is_the_static_equilibrium() {
        let v = vehicle_connectors();
        let t = track_connectors(Under::Ground);
        let conns = connections(Under::Ground);
        for (comp, list) in [("vehicle", &v), ("track", &t)] {
            for c in list.iter().filter(|c| c.kind == "input") {
                let n = conns
                    .iter()
                    .filter(|(_, _, ee, ec)| *ee == comp && *ec == c.name)
                    .count();
                assert_eq!(n, 1, "{comp}.{}", c.name);
            }
        }
        assert_eq!(conns.len(), 12);
        let s = TrackSetup::default();
        let Equilibrium {
            loads: q0,
            x,
            rail_z: z,
        } = s.equilibrium().unwrap();
        // The vehicle's static loads (about 110 kN per wheelset) press the rail down by about
        // 0.7 mm (UIC60 both rails, k ≈ 160 MN/m under a wheel, neighbours adding).
        for j in 0..4 {
            assert!(
                q0[j] > 5e4 && z[j] < -2e-4 && z[j] > -2e-3,
                "{j}: {} {}",
                q0[j],
                z[j]
            );
        }
        assert!((x[0] - 30.0).abs() < 1e-12);
        assert!((s.stop_time() - 0.5).abs() < 1e-12);
        let ssd = system_structure_ssd(&s);
        assert!(ssd.contains("<ssd:Component name=\"track\""));
        assert!(ssd.contains("stepSize=\"1e-5\""));
    }
}

#[cfg(test)]
mod bridge_tests {
    use super::*;

    /// On the bridge the start is the static equilibrium on the laid track (the coach on the
    /// approach, 12 m before the span): the rail sinks by a fraction of a millimetre to a
    /// millimetre under each wheelset; the component is `bridge` carrying the wheelsets of the
    /// vehicle on the rigid track.
    #[test]
    fn the_bridge_system_binds_the_track_layer_and_its_static_equilibrium() {
        let s = TrackSetup::on_bridge();
        let e = s.equilibrium().unwrap();
        for j in 0..4 {
            assert!(
                e.rail_z[j] < -2e-4 && e.rail_z[j] > -2e-3,
                "{j}: {}",
                e.rail_z[j]
            );
        }
        let p = s.parameters().unwrap();
        assert!(p.iter().any(|(c, n, v)| c == "bridge"
            && n == "track_layer"
            && matches!(v, Value::Integer(2))));
        assert!(p.iter().any(|(c, n, v)| c == "vehicle"
            && n == "track_model"
            && matches!(v, Value::Integer(1))));
        // Every input of either component is connected once, the bridge's eta (a smooth rail)
        // excepted.
        let conns = connections(Under::Bridge);
        for (comp, list) in [
            ("vehicle", vehicle_side(Under::Bridge)),
            ("bridge", track_connectors(Under::Bridge)),
        ] {
            for c in list.iter().filter(|c| c.kind == "input") {
                let n = conns
                    .iter()
                    .filter(|(_, _, ee, ec)| *ee == comp && *ec == c.name)
                    .count();
                assert_eq!(n, 1, "{comp}.{}", c.name);
            }
        }
        let ssd = system_structure_ssd(&s);
        assert!(ssd.contains("name=\"VehicleTrackBridge\""));
        assert!(ssd.contains("<ssd:Component name=\"bridge\""));
        assert!(ssd.contains("resources/RailBridgeTrack.fmu"));
        assert!(ssd.contains("stepSize=\"1e-3\"") || ssd.contains("stepSize=\"0.001\""));
        assert_eq!(connections(Under::Bridge).len(), 16);
    }
}
