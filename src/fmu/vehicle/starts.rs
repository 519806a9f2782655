//! The parameter start values an importer gives RailVehicle for a parameter set: every
//! [`PARAMS`] entry, `bending_modes` and `equipment` (its code), and, on the external track
//! (`track_model = 5`, the rail given by another FMU), `speed` and `x_start`. Plain data, as
//! the names of [`super::variables`] and edition-free values, so any master can set them.

use crate::model::TrackModel;
use crate::params::{Params, PARAMS};

use super::variables::equipment_code;

/// A parameter's start value, whatever the edition (FMI 2.0 `Real`/`Integer`, FMI 3.0
/// `Float64`/`Int32`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// A real value.
    Real(f64),
    /// An integer value.
    Integer(i32),
}

/// The start values of a vehicle with the parameters `p`: every [`PARAMS`] entry in table
/// order, then `bending_modes` and `equipment`.
pub fn vehicle_starts(p: &Params) -> Vec<(&'static str, Start)> {
    let mut v: Vec<(&'static str, Start)> = PARAMS
        .iter()
        .map(|i| (i.name, Start::Real(i.get(p))))
        .collect();
    v.push(("bending_modes", Start::Integer(p.bending_modes as i32)));
    v.push(("equipment", Start::Integer(equipment_code(p.equipment))));
    v
}

/// The start values of a vehicle on the external track ([`TrackModel::External`]): those of
/// [`vehicle_starts`], then `track_model`, `speed` (V, m/s) and `x_start` (position of
/// wheelset 1 at t = 0, m).
pub fn external_track_starts(p: &Params, speed: f64, x_start: f64) -> Vec<(&'static str, Start)> {
    let mut v = vehicle_starts(p);
    v.push(("track_model", Start::Integer(TrackModel::External.code())));
    v.push(("speed", Start::Real(speed)));
    v.push(("x_start", Start::Real(x_start)));
    v
}

/// The start values of a vehicle on the rigid track whose wheelsets another FMU carries
/// (RailBridge with `track_layer = 2`, through `eta` and `eta_rate`): those of
/// [`vehicle_starts`], then `track_model` ([`TrackModel::Rigid`]), `speed` (V, m/s) and
/// `x_start` (position of wheelset 1 at t = 0, m).
pub fn rigid_track_starts(p: &Params, speed: f64, x_start: f64) -> Vec<(&'static str, Start)> {
    let mut v = vehicle_starts(p);
    v.push(("track_model", Start::Integer(TrackModel::Rigid.code())));
    v.push(("speed", Start::Real(speed)));
    v.push(("x_start", Start::Real(x_start)));
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmu::variable::{Causality, Type};
    use crate::fmu::vehicle::variables::{equipment_from_code, variables};
    use crate::params::{preset, PRESET_NAMES};

    #[test]
    fn every_start_is_a_parameter_of_its_type() {
        let table = variables();
        let p = Params::default();
        let starts = external_track_starts(&p, 50.0, -1.0);
        assert_eq!(starts.len(), PARAMS.len() + 5);
        for (name, s) in &starts {
            let var = table
                .iter()
                .find(|v| v.name == *name)
                .unwrap_or_else(|| panic!("{name} is not a RailVehicle variable"));
            assert_eq!(var.causality, Causality::Parameter, "{name}");
            match (s, &var.ty) {
                (Start::Real(_), Type::Real { .. }) => {}
                (Start::Integer(i), Type::Integer { min, max, .. }) => {
                    assert!(min.map_or(true, |m| *i >= m) && max.map_or(true, |m| *i <= m));
                }
                _ => panic!("{name}: {s:?} does not match {:?}", var.ty),
            }
        }
        assert!(starts.contains(&("track_model", Start::Integer(5))));
        let rigid = rigid_track_starts(&p, 50.0, -1.0);
        assert!(rigid.contains(&("track_model", Start::Integer(1))));
        assert_eq!(rigid.len(), starts.len());
    }

    #[test]
    fn the_starts_round_trip_every_preset() {
        for name in PRESET_NAMES {
            let p = preset(name).unwrap();
            let mut q = Params::default();
            for (n, s) in vehicle_starts(&p) {
                match (n, s) {
                    ("bending_modes", Start::Integer(i)) => q.bending_modes = i as u32,
                    ("equipment", Start::Integer(i)) => {
                        q.equipment = equipment_from_code(i).unwrap()
                    }
                    (n, Start::Real(x)) => {
                        PARAMS.iter().find(|i| i.name == n).unwrap().set(&mut q, x)
                    }
                    other => panic!("unexpected start {other:?}"),
                }
            }
            assert_eq!(q, p, "{name}");
        }
    }
}
