//! `railvib passage`: the monolithic vehicle–bridge passage
//! ([`railvib::bridge::coupled::monolithic_passage`]: vehicle on the external track and the
//! span as one time-varying linear system, RK4) as a CSV time series, with the default bridge
//! of `RailBridge.fmu`. The regression kit takes its rail displacements as the input and its
//! carbody accelerations as the reference of the vehicle-on-bridge bundle.

use crate::common::{emit, outln, ModelArgs};
use railvib::bridge::coupled::{monolithic_passage, PassageSpec};
use railvib::bridge::BridgeParams;

/// Arguments of `railvib passage`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    model: ModelArgs,
    /// Running speed, km/h.
    #[arg(long, default_value_t = 200.0)]
    speed_kmh: f64,
    /// Position of wheelset 1 at t = 0, m from the left support (negative: before the span).
    #[arg(long, default_value_t = -1.0, allow_hyphen_values = true)]
    x_start: f64,
    /// Output interval, s.
    #[arg(long, default_value_t = 1e-4)]
    step: f64,
    /// RK4 steps per output interval.
    #[arg(long, default_value_t = 5)]
    substeps: usize,
    /// Simulated time, s.
    #[arg(long, default_value_t = 1.5)]
    stop_time: f64,
}

/// Prints the passage as CSV.
pub fn run(a: Args) -> Result<(), String> {
    let p = a.model.parameters()?;
    let bridge = BridgeParams::default();
    let spec = PassageSpec {
        speed: a.speed_kmh / 3.6,
        x_start: a.x_start,
        t_end: a.stop_time,
        dt_out: a.step,
        substeps: a.substeps,
    };
    let r = monolithic_passage(&p, &bridge, &spec).map_err(|e| e.to_string())?;
    let mut o = String::new();
    outln!(
        o,
        "time,z_midspan,acc_midspan,acc_centre,acc_bogie1,acc_bogie2,rail_z[1],rail_z[2],rail_z[3],rail_z[4],wheel_load[1],wheel_load[2],wheel_load[3],wheel_load[4]"
    );
    for i in 0..r.time.len() {
        let z = r.rail_z[i];
        let q = r.wheel_load[i];
        outln!(
            o,
            "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            r.time[i],
            r.z_midspan[i],
            r.acc_midspan[i],
            r.acc_centre[i],
            r.acc_bogie1[i],
            r.acc_bogie2[i],
            z[0],
            z[1],
            z[2],
            z[3],
            q[0],
            q[1],
            q[2],
            q[3]
        );
    }
    emit(&o)
}
