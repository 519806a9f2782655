//! The coupled vehicle–bridge system as FMUs: the component names and the connections, one
//! list for `railvib cosim`, the SSP that `fmu-build` writes, and the tests — for one coach
//! (components `vehicle` and `bridge`) or a train of N coaches on one bridge (`vehicle1` …
//! `vehicleN` and `bridge`, the bridge with `n_loads = 4N`).

use super::coupled::Train;
use super::track_on_span::TrackOnSpan;
use super::tracked::lags;
use super::N_LOADS;
use crate::model::{Model, TrackModel, G};
use crate::params::{ParamError, Params};

/// Name of the RailVehicle component of a one-coach system (`track_model = 5`).
pub const VEHICLE: &str = "vehicle";
/// Name of the RailBridge component.
pub const BRIDGE: &str = "bridge";
/// Largest train the bridge FMU carries: its 64 loads are 16 coaches of four wheelsets.
pub const MAX_COSIM_COACHES: usize = crate::bridge::MAX_LOADS / N_LOADS;

/// One connection: the output `from.1` of component `from.0` drives the input `to.1` of `to.0`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Link {
    /// (component, output variable).
    pub from: (String, String),
    /// (component, input variable).
    pub to: (String, String),
}

impl Link {
    fn new(from: (&str, String), to: (&str, String)) -> Self {
        Link {
            from: (from.0.to_string(), from.1),
            to: (to.0.to_string(), to.1),
        }
    }
}

/// The component name of coach `c` (1-based, 1 = leading) of a train of `coaches`: `vehicle`
/// for a single coach (the names of the one-coach system), else `vehicle1` … `vehicleN`.
pub fn vehicle_name(c: usize, coaches: usize) -> String {
    if coaches == 1 {
        VEHICLE.to_string()
    } else {
        format!("{VEHICLE}{c}")
    }
}

/// The outputs a master records of a passage of `coaches` coaches, as `component.variable`:
/// the bridge's `z_midspan`, `acc_midspan`, `acc_midspan_en`, `theta_left`, `theta_right`;
/// each coach's `acc_centre`, `acc_bogie1`, `acc_bogie2`; the bridge's `rail_z[l]`; each
/// coach's `wheel_load[j]` and `contact_lost[j]`; and the leading coach's `x_wheelset[1]`.
pub fn recorded_outputs(coaches: usize) -> Vec<String> {
    let mut v: Vec<String> = [
        "z_midspan",
        "acc_midspan",
        "acc_midspan_en",
        "theta_left",
        "theta_right",
    ]
    .iter()
    .map(|a| format!("{BRIDGE}.{a}"))
    .collect();
    for c in 1..=coaches {
        for a in ["acc_centre", "acc_bogie1", "acc_bogie2"] {
            v.push(format!("{}.{a}", vehicle_name(c, coaches)));
        }
    }
    v.extend((1..=N_LOADS * coaches).map(|l| format!("{BRIDGE}.rail_z[{l}]")));
    for var in ["wheel_load", "contact_lost"] {
        for c in 1..=coaches {
            v.extend((1..=N_LOADS).map(|j| format!("{}.{var}[{j}]", vehicle_name(c, coaches))));
        }
    }
    v.push(format!("{}.x_wheelset[1]", vehicle_name(1, coaches)));
    v
}

/// The twelve connections of one coach, per wheelset j = 1…4: the wheel load loads the span
/// (`wheel_load[j] → force[j]`, N, positive downward), the wheelset's position places it
/// (`x_wheelset[j] → x_load[j]`, m), and the deck under it is the vehicle's rail
/// (`rail_z[j] → rail_z[j]`, m, positive upward).
pub fn connections() -> Vec<Link> {
    train_connections(1)
}

/// The 12N connections of a train of N coaches on one bridge: coach c's (1-based) wheelset j
/// is the bridge's load l = 4(c − 1) + j: `vehicleC.wheel_load[j] → bridge.force[l]`,
/// `vehicleC.x_wheelset[j] → bridge.x_load[l]`, `bridge.rail_z[l] → vehicleC.rail_z[j]`. For
/// N = 1 these are [`connections`].
pub fn train_connections(coaches: usize) -> Vec<Link> {
    (1..=coaches)
        .flat_map(|c| {
            let v = vehicle_name(c, coaches);
            (1..=N_LOADS).flat_map(move |j| {
                let l = N_LOADS * (c - 1) + j;
                [
                    Link::new(
                        (&v, format!("wheel_load[{j}]")),
                        (BRIDGE, format!("force[{l}]")),
                    ),
                    Link::new(
                        (&v, format!("x_wheelset[{j}]")),
                        (BRIDGE, format!("x_load[{l}]")),
                    ),
                    Link::new(
                        (BRIDGE, format!("rail_z[{l}]")),
                        (&v, format!("rail_z[{j}]")),
                    ),
                ]
            })
        })
        .collect()
}

/// The 16N connections of a train of N coaches on the rigid track (RailVehicle
/// `track_model = 1`) over RailBridge carrying their wheelsets (`track_layer = 2`), coupled at
/// the primary suspension. Per load l = 4(c − 1) + j: coach c's primary suspension pushes
/// wheelset l (`vehicleC.wheel_load[j] → bridge.force[l]`, N) and places it
/// (`vehicleC.x_wheelset[j] → bridge.x_load[l]`, m), and the wheelset is the vehicle's track
/// (`bridge.wheel_z[l] → vehicleC.eta[j]`, m; `bridge.wheel_zdot[l] → vehicleC.eta_rate[j]`,
/// m/s).
pub fn wheelset_connections(coaches: usize) -> Vec<Link> {
    (1..=coaches)
        .flat_map(|c| {
            let v = vehicle_name(c, coaches);
            (1..=N_LOADS).flat_map(move |j| {
                let l = N_LOADS * (c - 1) + j;
                let down = |a: &str, b: &str| {
                    Link::new((&v, format!("{a}[{j}]")), (BRIDGE, format!("{b}[{l}]")))
                };
                let up = |a: &str, b: &str| {
                    Link::new((BRIDGE, format!("{a}[{l}]")), (&v, format!("{b}[{j}]")))
                };
                [
                    down("wheel_load", "force"),
                    down("x_wheelset", "x_load"),
                    up("wheel_z", "eta"),
                    up("wheel_zdot", "eta_rate"),
                ]
            })
        })
        .collect()
}

/// The outputs a master records of a passage over RailBridge carrying the wheelsets: those of
/// [`recorded_outputs`] with the wheel–rail forces read from the bridge
/// (`bridge.wheel_load[l]`) in place of the coaches' `wheel_load[j]` and `contact_lost[j]`
/// (which on the rigid track are the primary suspension's).
pub fn wheelset_recorded_outputs(coaches: usize) -> Vec<String> {
    let mut v: Vec<String> = recorded_outputs(coaches)
        .into_iter()
        .filter(|n| !(n.contains(".wheel_load[") || n.contains(".contact_lost[")))
        .collect();
    v.extend((1..=N_LOADS * coaches).map(|l| format!("{BRIDGE}.wheel_load[{l}]")));
    v
}

/// The coupled static start of a train over RailBridge carrying its wheelsets (the start
/// values [`wheelset_connections`] needs: the static wheel loads on the rigid track at their
/// places, the rail's static deflection under them; what is left out, the second-order
/// feedback of that deflection on the loads, dies out within a run-in), per load
/// l = 4(c − 1) + j.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelsetStart {
    /// x_l — the load's position at the start, m from the left abutment (the bridge's
    /// `x_load[l]`).
    pub x: Vec<f64>,
    /// Q_l0 — the coach's static wheel load on the rigid track, N (the bridge's `force[l]`).
    pub force: Vec<f64>,
    /// The rail's static displacement under the load, m, up (the coach's `eta[j]`).
    pub eta: Vec<f64>,
}

impl WheelsetStart {
    /// The static start of `train` (coaches of `vehicle`) on the track `span`, coach 1's
    /// wheelset 1 at `x_start` (m from the left abutment).
    pub fn new(
        vehicle: &Params,
        train: &Train,
        span: &TrackOnSpan,
        x_start: f64,
    ) -> Result<Self, ParamError> {
        let q0 = Model::build(vehicle, TrackModel::Rigid)?.static_wheel_loads(G);
        let x: Vec<f64> = lags(vehicle, train).iter().map(|d| x_start - d).collect();
        let force: Vec<f64> = (0..x.len()).map(|l| q0[l % N_LOADS]).collect();
        let loads: Vec<(f64, f64)> = x.iter().copied().zip(force.iter().copied()).collect();
        let eta = span.static_rail_z(&loads);
        Ok(WheelsetStart { x, force, eta })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_input_is_driven_once() {
        for n in [1, 3, 16] {
            let c = train_connections(n);
            assert_eq!(c.len(), 12 * n);
            let mut inputs: Vec<_> = c.iter().map(|l| l.to.clone()).collect();
            inputs.sort();
            inputs.dedup();
            assert_eq!(inputs.len(), 12 * n);
        }
        assert_eq!(connections(), train_connections(1));
        let c = train_connections(3);
        assert!(c.contains(&Link::new(
            ("vehicle3", "wheel_load[2]".into()),
            (BRIDGE, "force[10]".into())
        )));
        assert_eq!(MAX_COSIM_COACHES, 16);
    }

    #[test]
    fn every_input_on_the_wheelsets_is_driven_once_and_recorded_where_it_is() {
        let c = wheelset_connections(3);
        assert_eq!(c.len(), 16 * 3);
        let mut inputs: Vec<_> = c.iter().map(|l| l.to.clone()).collect();
        inputs.sort();
        inputs.dedup();
        assert_eq!(inputs.len(), 16 * 3);
        assert!(c.contains(&Link::new(
            (BRIDGE, "wheel_zdot[7]".into()),
            ("vehicle2", "eta_rate[3]".into())
        )));
        let r = wheelset_recorded_outputs(2);
        assert!(r.contains(&"bridge.wheel_load[8]".to_string()));
        assert!(!r
            .iter()
            .any(|n| n.starts_with("vehicle") && n.contains("wheel_load")));
        assert_eq!(r.len(), recorded_outputs(2).len() - 8);
    }
}
