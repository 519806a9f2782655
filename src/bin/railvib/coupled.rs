//! The vehicle–bridge system of FMUs driven through the project's importer (`fmi_harness`, the
//! CLI's alone: the library may not depend on it), for `railvib cosim`: the components with the
//! model layer's parameter start values (`railvib::fmu::*::starts`), bridge first (or the
//! coaches first, `--order vehicle-first`), the connections of `railvib::bridge::system`, a
//! co-simulation or Model-Exchange run, and the recorded columns as the passage's signals
//! (`railvib::passage::recorded_signals`).

use crate::common::harness_error;
use fmi_harness::cosim::{cosimulate, Component, Connection, CosimOptions, CosimResult};
use fmi_harness::me::{me_simulate, MeOptions};
use fmi_harness::{Fmu, StartValue};
use railvib::bridge::coupled::{Train, TrainPassage};
use railvib::bridge::system::{train_connections, vehicle_name};
use railvib::bridge::BridgeParams;
use railvib::fmu::bridge::starts::bridge_starts;
use railvib::fmu::vehicle::starts::{external_track_starts, Start};
use railvib::params::Params;
use railvib::passage::run::SolverStats;
use railvib::passage::{grid_spec, recorded_signals, reference_passage};
use railvib::passage::{PassageFigures, PassageSignals};

/// What one coupled run needs besides the FMUs.
#[derive(Clone)]
pub struct Setup {
    pub train: Train,
    pub params: Params,
    pub bridge: BridgeParams,
    pub speed: f64,
    pub x_start: f64,
    pub options: CosimOptions,
    /// Gauss–Seidel order: the bridge steps first.
    pub bridge_first: bool,
}

impl Setup {
    /// The same passage at `speed` with the step `h`, to `t_end` rounded up to it.
    pub fn with_step(&self, speed: f64, h: f64, t_end: f64) -> Setup {
        let mut s = self.clone();
        (s.speed, s.options.step_size) = (speed, h);
        s.options.stop_time = (t_end / h - 1e-9).ceil().max(1.0) * h;
        s
    }

    /// The monolithic reference on this run's communication grid.
    pub fn reference(&self, sub: Option<usize>) -> Result<TrainPassage, String> {
        let (o, (p, b)) = (&self.options, (&self.params, &self.bridge));
        let spec = grid_spec(self.speed, self.x_start, o.stop_time, o.step_size, sub);
        reference_passage(p, b, &self.train, &spec).map_err(|e| e.to_string())
    }

    /// The components — the bridge, then coach c at `x_start − (c − 1)·d` (the coaches first
    /// with `--order vehicle-first`) — and their connections.
    pub fn system<'f>(
        &self,
        vehicle: &'f Fmu,
        bridge: &'f Fmu,
    ) -> (Vec<Component<'f>>, Vec<Connection>) {
        let n = self.train.coaches;
        let starts = |v: Vec<(&str, Start)>| -> Vec<(String, StartValue)> {
            let value = |s| match s {
                Start::Real(x) => StartValue::Real(x),
                Start::Integer(i) => StartValue::Integer(i),
            };
            v.into_iter()
                .map(|(k, s)| (k.to_string(), value(s)))
                .collect()
        };
        let mut v = vec![Component {
            name: "bridge".into(),
            fmu: bridge,
            parameters: starts(bridge_starts(&self.bridge, 4 * n)),
        }];
        for c in 1..=n {
            let x = self.x_start - (c - 1) as f64 * self.train.coach_length;
            let parameters = starts(external_track_starts(&self.params, self.speed, x));
            v.push(Component {
                name: vehicle_name(c, n),
                fmu: vehicle,
                parameters,
            });
        }
        if !self.bridge_first {
            v.rotate_left(1);
        }
        let name = |(c, v): &(String, String)| format!("{c}.{v}");
        let links = train_connections(n)
            .iter()
            .map(|l| Connection::new(name(&l.from), name(&l.to)))
            .collect();
        (v, links)
    }

    pub fn cosim(&self, vehicle: &Fmu, bridge: &Fmu) -> Result<CosimResult, String> {
        let (components, connections) = self.system(vehicle, bridge);
        cosimulate(&components, &connections, &self.options).map_err(harness_error)
    }

    /// The passage with the Model-Exchange master, output every step.
    pub fn me(
        &self,
        vehicle: &Fmu,
        bridge: &Fmu,
        (rtol, atol): (f64, Option<f64>),
    ) -> Result<(CosimResult, SolverStats), String> {
        let o = &self.options;
        let options = MeOptions {
            start_time: o.start_time,
            stop_time: o.stop_time,
            output_interval: o.step_size,
            rtol,
            atol,
            outputs: o.outputs.clone(),
            logging_on: o.logging_on,
            echo_log: o.echo_log,
            ..MeOptions::default()
        };
        let (components, connections) = self.system(vehicle, bridge);
        let r = me_simulate(&components, &connections, &options).map_err(harness_error)?;
        let st = &r.stats;
        let stats = SolverStats {
            states: st.states,
            event_indicators: st.event_indicators,
            accepted_steps: st.accepted_steps,
            rejected_steps: st.rejected_steps,
            rhs_evaluations: st.rhs_evaluations,
            events: st.event_times.len(),
        };
        Ok((r.result, stats))
    }

    /// The figures of the passage with the step `h` to `t_end`, and the samples recorded.
    pub fn figures(
        &self,
        vehicle: &Fmu,
        bridge: &Fmu,
        speed: f64,
        h: f64,
        t_end: f64,
    ) -> Result<(PassageFigures, usize), String> {
        let r = self.with_step(speed, h, t_end).cosim(vehicle, bridge)?;
        Ok((
            PassageFigures::of_signals(&signals(&r, self.train.coaches)?, t_end),
            r.time.len(),
        ))
    }
}

/// The recorded signals of a run of `n` coaches.
pub fn signals(r: &CosimResult, n: usize) -> Result<PassageSignals<'_>, String> {
    recorded_signals(&r.time, n, |name| r.column(name)).map_err(|e| e.to_string())
}
