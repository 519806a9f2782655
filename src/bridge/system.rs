//! The coupled vehicle–bridge system as two FMUs: the component names and the connections,
//! one list for `railvib cosim`, the SSP that `fmu-build` writes, and the tests.

/// Name of the RailVehicle component (`track_model = 5`).
pub const VEHICLE: &str = "vehicle";
/// Name of the RailBridge component.
pub const BRIDGE: &str = "bridge";

/// One connection: the output `from.1` of component `from.0` drives the input `to.1` of `to.0`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Link {
    /// (component, output variable).
    pub from: (&'static str, String),
    /// (component, input variable).
    pub to: (&'static str, String),
}

impl Link {
    fn new(from: (&'static str, String), to: (&'static str, String)) -> Self {
        Link { from, to }
    }
}

/// The twelve connections, per wheelset j = 1…4: the wheel load loads the span
/// (`wheel_load[j] → force[j]`, N, positive downward), the wheelset's position places it
/// (`x_wheelset[j] → x_load[j]`, m), and the deck under it is the vehicle's rail
/// (`rail_z[j] → rail_z[j]`, m, positive upward).
pub fn connections() -> Vec<Link> {
    (1..=4)
        .flat_map(|j| {
            [
                Link::new(
                    (VEHICLE, format!("wheel_load[{j}]")),
                    (BRIDGE, format!("force[{j}]")),
                ),
                Link::new(
                    (VEHICLE, format!("x_wheelset[{j}]")),
                    (BRIDGE, format!("x_load[{j}]")),
                ),
                Link::new(
                    (BRIDGE, format!("rail_z[{j}]")),
                    (VEHICLE, format!("rail_z[{j}]")),
                ),
            ]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_input_is_driven_once() {
        let c = connections();
        assert_eq!(c.len(), 12);
        let mut inputs: Vec<_> = c.iter().map(|l| l.to.clone()).collect();
        inputs.sort();
        inputs.dedup();
        assert_eq!(inputs.len(), 12);
    }
}
