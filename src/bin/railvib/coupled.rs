//! The vehicle–bridge system of FMUs driven through the project's importer (`fmi_harness`, the
//! CLI's alone: the library may not depend on it), for `railvib cosim`: the components with the
//! model layer's parameter start values (`railvib::fmu::*::starts`), bridge first (or the
//! coaches first, `--order vehicle-first`), the connections of `railvib::bridge::system`, a
//! co-simulation or Model-Exchange run, and the recorded columns as the passage's signals
//! (`railvib::passage::recorded_signals`).
//!
//! On a track (`--track`), RailBridge carries the wheelsets on its track layer
//! (`track_layer = 2`) and the coaches run on the rigid track, coupled at the primary
//! suspension (`railvib::bridge::system::wheelset_connections`). The run starts
//! `railvib::bridge::tracked::RUN_IN` early in the coupled static equilibrium, as the
//! monolithic reference does, and is recorded from t = 0.

use crate::common::harness_error;
use fmi_harness::cosim::{cosimulate, Component, Connection, CosimOptions, CosimResult};
use fmi_harness::me::{me_simulate, MeOptions};
use fmi_harness::{Fmu, StartValue};
use railvib::bridge::coupled::{PassageSpec, Train, TrainPassage};
use railvib::bridge::system::{train_connections, vehicle_name, wheelset_connections};
use railvib::bridge::system::{wheelset_recorded_outputs, Link, WheelsetStart, BRIDGE};
use railvib::bridge::track_on_span::TrackOnSpan;
use railvib::bridge::tracked::{monolithic_train_on_track, TrackLayer, RUN_IN};
use railvib::bridge::{BridgeParams, N_LOADS};
use railvib::fmu::bridge::starts::{bridge_starts, wheelset_layer_starts, WheelsetLayer};
use railvib::fmu::bridge::variables::LAYER_OFF;
use railvib::fmu::track::variables::{TRACK_TTB2D, TRACK_UIC60};
use railvib::fmu::vehicle::starts::{external_track_starts, rigid_track_starts, Start};
use railvib::params::Params;
use railvib::passage::report::TrackPreset;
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
    /// The track between the wheels and the deck (`--track`), if any.
    pub track: Option<TrackPreset>,
}

/// RailBridge's internal step with the wheelsets on its track (its `h_max`): the wheel loads
/// within 1 % of the monolithic model's dynamic peak at a 1-ms exchange (docs/track.md).
pub const WHEELSET_H_MAX: f64 = 1e-5;

/// The longest `approach` RailBridge takes, m.
const MAX_APPROACH: f64 = 1e4;

/// The reference's step on a track: Newmark at RailBridge's internal step, so that the
/// printed differences are the coupling's, not the reference's own step error.
const TRACK_REFERENCE_STEP: f64 = WHEELSET_H_MAX;

/// RailBridge's `track` code of a preset.
fn track_code(t: &TrackPreset) -> i32 {
    if t.name == "ttb2d" {
        TRACK_TTB2D
    } else {
        TRACK_UIC60
    }
}

/// The passage on a track as FMUs: the track laid as RailBridge lays it, its `approach`, the
/// coupled static start and the run-in's steps.
struct OnTrack {
    span: TrackOnSpan,
    approach: f64,
    start: WheelsetStart,
    /// Communication steps before t = 0.
    n_pre: usize,
}

impl Setup {
    /// The same passage at `speed` with the step `h`, to `t_end` rounded up to it.
    pub fn with_step(&self, speed: f64, h: f64, t_end: f64) -> Setup {
        let mut s = self.clone();
        (s.speed, s.options.step_size) = (speed, h);
        s.options.stop_time = (t_end / h - 1e-9).ceil().max(1.0) * h;
        s
    }

    /// The passage's spec on this run's communication grid.
    fn spec(&self, sub: Option<usize>) -> PassageSpec {
        let o = &self.options;
        grid_spec(self.speed, self.x_start, o.stop_time, o.step_size, sub)
    }

    /// The monolithic reference on this run's communication grid (on the track RailBridge
    /// lays, if there is one).
    pub fn reference(&self, sub: Option<usize>) -> Result<TrainPassage, String> {
        let (p, b, spec) = (&self.params, &self.bridge, self.spec(sub));
        match self.on_track()? {
            None => reference_passage(p, b, &self.train, &spec),
            Some(t) => {
                let layer = TrackLayer::of_span(&t.span);
                let h = self.options.step_size;
                let substeps = sub.unwrap_or(((h / TRACK_REFERENCE_STEP) - 1e-9).ceil() as usize);
                let spec = PassageSpec {
                    substeps: substeps.max(1),
                    ..spec
                };
                monolithic_train_on_track(p, &self.train, b, &layer, &spec)
            }
        }
        .map_err(|e| e.to_string())
    }

    /// On a track: the track RailBridge lays for this passage, its static start from
    /// [`RUN_IN`] before `x_start` (a whole number of steps, as the reference's run-in).
    fn on_track(&self) -> Result<Option<OnTrack>, String> {
        let Some(track) = &self.track else {
            return Ok(None);
        };
        let (p, b, h) = (&self.params, &self.bridge, self.options.step_size);
        let n_pre = (RUN_IN / self.speed / h).ceil() as usize;
        let t_pre = n_pre as f64 * h;
        let x0 = self.x_start - self.speed * t_pre;
        // The track covers the run as run: from x0 (its run-in is up to V·h longer than
        // RUN_IN) to the end.
        let spec = PassageSpec {
            x_start: x0 + RUN_IN,
            t_end: self.options.stop_time + t_pre - RUN_IN / self.speed,
            ..self.spec(None)
        };
        let approach = TrackLayer::approach_for_passage(p, b, &self.train, &spec);
        if approach > MAX_APPROACH {
            return Err(format!(
                "--track: the run needs {approach:.0} m of track beyond an abutment (from \
                 --x-start, --t-end, --speed-kmh and the train); RailBridge lays at most \
                 {MAX_APPROACH:.0} m"
            ));
        }
        let span = TrackOnSpan::laid(b, &track.params, approach).map_err(|e| e.to_string())?;
        let start = WheelsetStart::new(p, &self.train, &span, x0).map_err(|e| e.to_string())?;
        Ok(Some(OnTrack {
            span,
            approach,
            start,
            n_pre,
        }))
    }

    /// The components — the bridge, then coach c at `x_start − (c − 1)·d` (the coaches first
    /// with `--order vehicle-first`) — and their connections; `on` a track, the bridge
    /// carrying the wheelsets and the coaches on the rigid track, from their static start.
    fn system<'f>(
        &self,
        vehicle: &'f Fmu,
        bridge: &'f Fmu,
        on: Option<(&TrackPreset, &OnTrack)>,
    ) -> (Vec<Component<'f>>, Vec<Connection>) {
        let n = self.train.coaches;
        let value = |s| match s {
            Start::Real(x) => StartValue::Real(x),
            Start::Integer(i) => StartValue::Integer(i),
        };
        let starts = |v: Vec<(&str, Start)>| -> Vec<(String, StartValue)> {
            v.into_iter()
                .map(|(k, s)| (k.to_string(), value(s)))
                .collect()
        };
        let mut parameters = starts(bridge_starts(&self.bridge, 4 * n));
        if let Some((preset, t)) = on {
            let layer = WheelsetLayer {
                track: track_code(preset),
                elements_per_bay: preset.params.elements_per_bay,
                approach: t.approach,
                h_max: WHEELSET_H_MAX.min(self.options.step_size),
            };
            let more = wheelset_layer_starts(&layer, &self.params, &t.start);
            parameters.extend(more.into_iter().map(|(k, s)| (k, value(s))));
        } else {
            // On the bare deck, whatever the FMU's default (RailBridgeTrack's is 2: a vehicle
            // coupled at the contact would push a second wheelset there).
            parameters.push(("track_layer".into(), StartValue::Integer(LAYER_OFF)));
        }
        let mut v = vec![Component {
            name: BRIDGE.into(),
            fmu: bridge,
            parameters,
        }];
        for c in 1..=n {
            let x = self.x_start - (c - 1) as f64 * self.train.coach_length;
            let parameters = match on {
                None => starts(external_track_starts(&self.params, self.speed, x)),
                Some((_, t)) => {
                    let x = x - self.speed * t.n_pre as f64 * self.options.step_size;
                    let mut s = starts(rigid_track_starts(&self.params, self.speed, x));
                    for j in 1..=N_LOADS {
                        let eta = t.start.eta[N_LOADS * (c - 1) + j - 1];
                        s.push((format!("eta[{j}]"), StartValue::Real(eta)));
                    }
                    s
                }
            };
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
        let links: Vec<Link> = match on {
            None => train_connections(n),
            Some(_) => wheelset_connections(n),
        };
        let links = links
            .iter()
            .map(|l| Connection::new(name(&l.from), name(&l.to)))
            .collect();
        (v, links)
    }

    /// The co-simulated passage. On a track it runs the run-in first and is returned from
    /// t = 0 on, the bridge's wheel–rail forces recorded as the coaches' `wheel_load[j]`
    /// (and `contact_lost[j]` where one pulls).
    pub fn cosim(&self, vehicle: &Fmu, bridge: &Fmu) -> Result<CosimResult, String> {
        let on = self.on_track()?;
        let on = self.track.as_ref().zip(on.as_ref());
        let (components, connections) = self.system(vehicle, bridge, on);
        let Some((_, t)) = on else {
            return cosimulate(&components, &connections, &self.options).map_err(harness_error);
        };
        let mut options = self.options.clone();
        let t_pre = t.n_pre as f64 * options.step_size;
        options.stop_time += t_pre;
        options.outputs = wheelset_recorded_outputs(self.train.coaches);
        let r = cosimulate(&components, &connections, &options).map_err(harness_error)?;
        Ok(from_run_in(r, self.train.coaches, t.n_pre))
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
        let (components, connections) = self.system(vehicle, bridge, None);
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

/// A run over the wheelsets on the track from its run-in's `n_pre` steps on, its time from
/// there: the bridge's `wheel_load[l]` become coach c's `wheel_load[j]` and `contact_lost[j]`
/// (1 where the linear contact pulls), l = 4(c − 1) + j.
fn from_run_in(r: CosimResult, coaches: usize, n_pre: usize) -> CosimResult {
    let t0 = r.time[n_pre.min(r.time.len() - 1)];
    let (mut names, mut columns) = (Vec::new(), Vec::new());
    for (name, col) in r.names.iter().zip(&r.columns) {
        let col = col[n_pre.min(col.len())..].to_vec();
        let load = name
            .strip_prefix(&format!("{BRIDGE}.wheel_load["))
            .and_then(|s| s.strip_suffix(']'))
            .and_then(|s| s.parse::<usize>().ok());
        match load {
            Some(l) => {
                let (c, j) = ((l - 1) / N_LOADS + 1, (l - 1) % N_LOADS + 1);
                let v = vehicle_name(c, coaches);
                let lost = col.iter().map(|&q| f64::from(u8::from(q < 0.0))).collect();
                names.push(format!("{v}.wheel_load[{j}]"));
                columns.push(col);
                names.push(format!("{v}.contact_lost[{j}]"));
                columns.push(lost);
            }
            None => {
                names.push(name.clone());
                columns.push(col);
            }
        }
    }
    let mut warnings = r.warnings;
    for w in &mut warnings {
        w.time -= t0;
    }
    CosimResult {
        time: r.time[n_pre.min(r.time.len())..]
            .iter()
            .map(|t| t - t0)
            .collect(),
        names,
        columns,
        warnings,
        logs: r.logs,
    }
}

/// The recorded signals of a run of `n` coaches.
pub fn signals(r: &CosimResult, n: usize) -> Result<PassageSignals<'_>, String> {
    recorded_signals(&r.time, n, |name| r.column(name)).map_err(|e| e.to_string())
}
