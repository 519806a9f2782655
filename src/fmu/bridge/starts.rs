//! The parameter start values an importer gives RailBridge for a span: `L`, `EI`, `mu`,
//! `zeta`, `n_modes`, and `n_loads` for more loads than one coach's four. Plain data, as the
//! names of [`super::variables`] and edition-free values ([`Start`]).

use super::variables::{LayerReal, RealParam, DEFAULT_N_LOADS, LAYER_WHEELS};
use crate::bridge::system::WheelsetStart;
use crate::bridge::BridgeParams;
pub use crate::fmu::vehicle::starts::Start;
use crate::params::Params;

/// The start values of the span `b` carrying `n_loads` moving loads (4 per coach): the Real
/// parameters in value-reference order, `n_modes`, and `n_loads` where it differs from the
/// table's start ([`DEFAULT_N_LOADS`], one coach).
pub fn bridge_starts(b: &BridgeParams, n_loads: usize) -> Vec<(&'static str, Start)> {
    let mut v: Vec<(&'static str, Start)> = RealParam::ALL
        .iter()
        .map(|r| (r.name(), Start::Real(r.get(b))))
        .collect();
    v.push(("n_modes", Start::Integer(b.n_modes as i32)));
    if n_loads != DEFAULT_N_LOADS {
        v.push(("n_loads", Start::Integer(n_loads as i32)));
    }
    v
}

/// The track layer carrying the wheelsets, as RailBridge's parameters take it.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelsetLayer {
    /// `track`: the preset's code (RailTrack's: 1 UIC60, 2 TTB-2D).
    pub track: i32,
    /// `elements_per_bay`.
    pub elements_per_bay: usize,
    /// `approach`: the track beyond each abutment, m.
    pub approach: f64,
    /// `h_max`: the largest internal step, s.
    pub h_max: f64,
}

/// The start values that put the track layer with the wheelsets (`track_layer = 2`) on the
/// span: `track_layer`, the `layer`'s parameters, `wheelset_mass` and `contact_stiffness`
/// (the `vehicle`'s m_w and k_H), and the coupled static start (`force[l]`, `x_load[l]`).
pub fn wheelset_layer_starts(
    layer: &WheelsetLayer,
    vehicle: &Params,
    start: &WheelsetStart,
) -> Vec<(String, Start)> {
    let mut v = vec![
        ("track_layer".to_string(), Start::Integer(LAYER_WHEELS)),
        ("track".to_string(), Start::Integer(layer.track)),
        (
            "elements_per_bay".to_string(),
            Start::Integer(layer.elements_per_bay as i32),
        ),
    ];
    for (r, x) in [
        (LayerReal::Approach, layer.approach),
        (LayerReal::HMax, layer.h_max),
        (LayerReal::WheelsetMass, vehicle.m_w),
        (LayerReal::ContactStiffness, vehicle.k_H),
    ] {
        v.push((r.name().to_string(), Start::Real(x)));
    }
    for (l, (x, q)) in start.x.iter().zip(&start.force).enumerate() {
        v.push((format!("force[{}]", l + 1), Start::Real(*q)));
        v.push((format!("x_load[{}]", l + 1), Start::Real(*x)));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bridge::MAX_LOADS;
    use crate::fmu::bridge::variables::variables;
    use crate::fmu::variable::{Causality, Type};

    #[test]
    fn every_start_is_a_parameter_of_its_type() {
        let table = variables();
        for n_loads in [DEFAULT_N_LOADS, 12, MAX_LOADS] {
            let starts = bridge_starts(&BridgeParams::default(), n_loads);
            assert_eq!(starts.len(), if n_loads == DEFAULT_N_LOADS { 5 } else { 6 });
            for (name, s) in &starts {
                let var = table
                    .iter()
                    .find(|v| v.name == *name)
                    .unwrap_or_else(|| panic!("{name} is not a RailBridge variable"));
                assert_eq!(var.causality, Causality::Parameter, "{name}");
                match (s, &var.ty) {
                    (Start::Real(_), Type::Real { .. }) => {}
                    (Start::Integer(i), Type::Integer { min, max, .. }) => {
                        assert!(min.map_or(true, |m| *i >= m) && max.map_or(true, |m| *i <= m));
                    }
                    _ => panic!("{name}: {s:?} does not match {:?}", var.ty),
                }
            }
        }
    }

    #[test]
    fn the_starts_round_trip_the_span() {
        let b = BridgeParams {
            l: 31.5,
            n_modes: 7,
            ..BridgeParams::default()
        };
        let mut q = BridgeParams::default();
        let mut n_loads = DEFAULT_N_LOADS;
        for (n, s) in bridge_starts(&b, 8) {
            match (n, s) {
                ("n_modes", Start::Integer(i)) => q.n_modes = i as usize,
                ("n_loads", Start::Integer(i)) => n_loads = i as usize,
                (n, Start::Real(x)) => RealParam::ALL
                    .iter()
                    .find(|r| r.name() == n)
                    .unwrap()
                    .set(&mut q, x),
                other => panic!("unexpected start {other:?}"),
            }
        }
        assert_eq!((q, n_loads), (b, 8));
    }
}
