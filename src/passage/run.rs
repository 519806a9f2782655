//! How a passage is computed — co-simulated FMUs, the FMUs as one Model-Exchange system, the
//! monolithic model, or a speed sweep — as plain options: their checks ([`RunOptions`]), and
//! the header lines and JSON keys of a computed passage's summary ([`PassageRun`]). The
//! messages name the options as `railvib cosim` spells them.

use super::report::PassageReport;
use super::ReferenceErrors;
use super::{train_end_time, EnChecks, PassageError, PassageFigures, PassageSignals};
use crate::bridge::coupled::{Train, TrainPassage, MAX_COACHES};
use crate::bridge::system::MAX_COSIM_COACHES;
use crate::bridge::BridgeParams;
use crate::params::Params;
use serde_json::{json, Value};

/// What computes the passage, as [`RunOptions::computation`] decides.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Computation {
    /// The FMUs through the co-simulation master.
    CoSimulation,
    /// The FMUs as one ODE system through the Model-Exchange master.
    ModelExchange,
    /// The monolithic train model alone (no FMUs).
    Monolithic,
    /// One passage per speed (co-simulated for one coach, monolithic for a train).
    Sweep,
}

/// The options of a passage run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// V — speed, km/h.
    pub speed_kmh: f64,
    /// Communication step (or output interval), s.
    pub step: f64,
    /// Position of the leading wheelset at t = 0, m.
    pub x_start: f64,
    /// End time, s (None: the last wheelset leaves the span, plus 1 s).
    pub t_end: Option<f64>,
    /// N_c — coaches, as given.
    pub coaches: usize,
    /// d — coach length, m.
    pub coach_length: f64,
    /// The monolithic model only.
    pub monolithic: bool,
    /// A speed sweep.
    pub sweep: bool,
    /// The Model-Exchange master instead of the co-simulation one.
    pub model_exchange: bool,
    /// Model Exchange: relative tolerance.
    pub rtol: f64,
    /// fmpy 0.3.32's master (connections from 0, accumulated time).
    pub fmpy_compatible: bool,
    /// The co-simulation scheme is Jacobi with held inputs (what fmpy's master is).
    pub jacobi_held: bool,
    /// Co-simulation: slopes from the exact output derivatives.
    pub output_derivatives: bool,
    /// Also the monolithic reference.
    pub reference: bool,
    /// A track layer between the wheels and the deck (`--track`): co-simulated or the
    /// monolithic model, not Model Exchange or a sweep.
    pub track: bool,
}

fn invalid(message: impl Into<String>) -> PassageError {
    PassageError::Options(message.into())
}

impl RunOptions {
    /// The train the options describe (at least one coach).
    pub fn train(&self) -> Train {
        Train {
            coaches: self.coaches.max(1),
            coach_length: self.coach_length,
        }
    }

    /// Checks speed, step, start position and end time, and that `--fmpy-compatible` comes
    /// with its scheme; returns the end time (given or the default of
    /// [`train_end_time`]) rounded up to a whole number of steps, so that the reference's
    /// output grid is the communication grid.
    pub fn end_time(&self, vehicle: &Params, bridge: &BridgeParams) -> Result<f64, PassageError> {
        for (name, v) in [("speed-kmh", self.speed_kmh), ("step", self.step)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(format!("--{name} must be positive, got {v}")));
            }
        }
        if !self.x_start.is_finite() {
            return Err(invalid(format!(
                "--x-start must be a number, got {}",
                self.x_start
            )));
        }
        let speed = self.speed_kmh / 3.6;
        let t_end = self
            .t_end
            .unwrap_or_else(|| train_end_time(vehicle, bridge, &self.train(), speed, self.x_start));
        if !(t_end.is_finite() && t_end > 0.0) {
            return Err(invalid(format!("--t-end must be positive, got {t_end}")));
        }
        if self.fmpy_compatible && !self.jacobi_held {
            return Err(invalid(
                "--fmpy-compatible reproduces fmpy's master, which is Jacobi with held inputs: \
                 use it with --scheme jacobi --extrapolation none",
            ));
        }
        Ok((t_end / self.step - 1e-9).ceil().max(1.0) * self.step)
    }

    /// Checks the train and the options that do not go together, and decides what computes
    /// the passage: a sweep, the monolithic model (`--monolithic`), Model Exchange or
    /// co-simulation.
    pub fn computation(&self, vehicle: &Params) -> Result<Computation, PassageError> {
        if self.track && self.fmpy_compatible && !self.monolithic {
            return Err(invalid(
                "--fmpy-compatible starts every connection at 0, which on a track throws the \
                 wheelsets off their coupled static start: use --scheme jacobi \
                 --extrapolation none for fmpy's scheme without it",
            ));
        }
        if self.track && (self.sweep || (self.model_exchange && !self.monolithic)) {
            return Err(invalid(
                "--track runs co-simulated (RailBridge carrying the wheelsets on its track \
                 layer, track_layer = 2) or with --monolithic: Model Exchange cannot carry \
                 the track layer (RailBridge refuses it there), and --sweep runs without one",
            ));
        }
        let n = self.coaches;
        if n != 1 || self.monolithic {
            if !(1..=MAX_COACHES).contains(&n) {
                return Err(invalid(format!(
                    "--coaches must be between 1 and {MAX_COACHES}, got {n}"
                )));
            }
            let monolithic = self.monolithic || (self.sweep && n > 1);
            if !monolithic && n > MAX_COSIM_COACHES {
                return Err(invalid(format!(
                    "--coaches {n}: the bridge FMU carries at most 64 loads, \
                     {MAX_COSIM_COACHES} coaches; --monolithic computes trains of up to \
                     {MAX_COACHES} coaches by the monolithic model"
                )));
            }
            let s = vehicle.wheelset_positions();
            let spread = s[0] - s[3];
            if !(self.coach_length.is_finite() && self.coach_length > spread) {
                return Err(invalid(format!(
                    "--coach-length must exceed the coach's wheelset spread 2a_c + 2a_b = \
                     {spread} m, got {}",
                    self.coach_length
                )));
            }
            if monolithic && (self.model_exchange || self.fmpy_compatible || self.reference) {
                return Err(invalid(
                    "--monolithic (and --sweep with --coaches N > 1) runs the monolithic model \
                     only: --interface, --fmpy-compatible and --reference do not apply",
                ));
            }
        }
        if self.sweep {
            if self.model_exchange || self.fmpy_compatible || self.t_end.is_some() {
                return Err(invalid(
                    "--sweep runs co-simulated passages of the default length: it does not \
                     take --interface me, --fmpy-compatible or --t-end",
                ));
            }
            return Ok(Computation::Sweep);
        }
        if self.monolithic {
            return Ok(Computation::Monolithic);
        }
        if !self.model_exchange {
            return Ok(Computation::CoSimulation);
        }
        if !(self.rtol.is_finite() && self.rtol > 0.0 && self.rtol < 1.0) {
            return Err(invalid(format!(
                "--rtol must be in (0, 1), got {}",
                self.rtol
            )));
        }
        if self.fmpy_compatible || self.output_derivatives {
            return Err(invalid(
                "--fmpy-compatible and --output-derivatives are co-simulation options; \
                 --interface me integrates the coupled system as one ODE",
            ));
        }
        Ok(Computation::ModelExchange)
    }
}

/// The statistics of a Model-Exchange integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SolverStats {
    /// Continuous states of the coupled system.
    pub states: usize,
    /// Event indicators.
    pub event_indicators: usize,
    /// Accepted steps.
    pub accepted_steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Events handled.
    pub events: usize,
}

/// Which master computed a passage, with its settings.
#[derive(Debug, Clone, PartialEq)]
pub enum Master<'a> {
    /// The co-simulation master.
    CoSimulation {
        /// The scheme's name (`jacobi`, `gauss-seidel`).
        scheme: &'a str,
        /// The scheme is Gauss–Seidel (the order is then part of its name in the title).
        gauss_seidel: bool,
        /// `vehicle-first` or `bridge-first`.
        order: &'a str,
        /// The extrapolation's name (`none`, `linear`).
        extrapolation: &'a str,
        /// Linear extrapolation asked for FMI 3.0 FMUs that declare no input derivatives
        /// (`der(…)` inputs; the inputs are held).
        held_fmi3: bool,
        /// fmpy's master.
        fmpy_compatible: bool,
    },
    /// The Model-Exchange master (DOP853).
    ModelExchange {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (None: rtol × each state's nominal).
        atol: Option<f64>,
        /// The integration's statistics.
        stats: SolverStats,
    },
}

impl Master<'_> {
    /// Heading of the summary's value column and where its EN figures come from
    /// ([`super::report::PassageReport::column`], [`super::report::PassageReport::source`]).
    pub fn column_and_source(&self) -> (&'static str, &'static str) {
        match self {
            Master::CoSimulation { .. } => ("co-sim", "co-simulation"),
            Master::ModelExchange { .. } => ("ME", "Model-Exchange"),
        }
    }
}

/// A computed passage: how, and what the master reported.
#[derive(Debug, Clone, PartialEq)]
pub struct PassageRun<'a> {
    /// V — speed, km/h.
    pub speed_kmh: f64,
    /// Communication step (or output interval), s.
    pub step: f64,
    /// End time, s.
    pub t_end: f64,
    /// Steps (output points) after t = 0.
    pub steps: usize,
    /// Steps that returned a warning.
    pub warnings: usize,
    /// Wall time of the run, s.
    pub wall: f64,
    /// N_c — coaches.
    pub coaches: usize,
    /// d — coach length, m.
    pub coach_length: f64,
    /// The master.
    pub master: Master<'a>,
    /// The track between the wheels and the deck (a preset's name), if any.
    pub track: Option<&'a str>,
}

impl PassageRun<'_> {
    /// The title: what was coupled, the speed, the scheme or the integrator, the step.
    pub fn title(&self) -> String {
        let (v, h_ms, n) = (self.speed_kmh, self.step * 1e3, self.coaches);
        match &self.master {
            Master::ModelExchange { rtol, atol, .. } => {
                let atol = atol
                    .map(|t| format!(", atol = {t:e}"))
                    .unwrap_or_else(|| ", atol = rtol × nominal".into());
                format!(
                    "Vehicle–bridge, {v} km/h: Model Exchange (DOP853, rtol = {rtol:e}{atol}), \
                     output every {h_ms} ms"
                )
            }
            Master::CoSimulation {
                scheme,
                gauss_seidel,
                order,
                extrapolation,
                held_fmi3,
                ..
            } => {
                let held = if *held_fmi3 {
                    " (FMI 3.0 FMUs: held, no input derivatives)"
                } else {
                    ""
                };
                let what = if n > 1 {
                    format!(
                        "Train–bridge ({n} coaches of d = {} m: {n} vehicle FMU instances, \
                         bridge n_loads = {})",
                        self.coach_length,
                        4 * n
                    )
                } else {
                    "Vehicle–bridge".to_string()
                };
                let scheme = if *gauss_seidel {
                    format!("{scheme} ({order})")
                } else {
                    scheme.to_string()
                };
                let on = self
                    .track
                    .map_or(String::new(), |t| format!(" on the {t} track"));
                format!("{what}{on}, {v} km/h: {scheme}/{extrapolation}{held}, h = {h_ms} ms")
            }
        }
    }

    /// The lines above the summary table: the title; the FMUs (`vehicle` + `bridge`, as
    /// shown), the steps and the end time; with Model Exchange the integrator's statistics.
    pub fn header(&self, vehicle: &str, bridge: &str) -> String {
        let (fmpy, points, stats) = match &self.master {
            Master::CoSimulation {
                fmpy_compatible, ..
            } => {
                let fmpy = if *fmpy_compatible {
                    " (fmpy-compatible start)"
                } else {
                    ""
                };
                (fmpy, "steps", None)
            }
            Master::ModelExchange { stats, .. } => ("", "output points", Some(stats)),
        };
        let mut o = format!(
            "{}\n{vehicle} + {bridge}: {} {points} to t = {:.4} s{fmpy}\n",
            self.title(),
            self.steps,
            self.t_end
        );
        if self.track.is_some() {
            o += "RailBridge carries the wheelsets on its track layer (track_layer = 2, \
                  internal steps of at most 10 us);\nthe coaches run on the rigid track, coupled at the \
                  primary suspension, from their static start 10 m before t = 0\n";
        }
        if let Some(st) = stats {
            o += &format!(
                "DOP853: {} states, {} accepted / {} rejected steps, {} right-hand sides, {} \
                 events; {:.3} s\n",
                st.states,
                st.accepted_steps,
                st.rejected_steps,
                st.rhs_evaluations,
                st.events,
                self.wall
            );
        }
        o
    }

    /// Adds the run's keys to a summary's JSON object ([`super::report::PassageReport::json`]):
    /// interface, tolerances and solver statistics (Model Exchange), scheme, order and
    /// extrapolation (co-simulation), speed, step, end time, steps, warnings, wall time.
    pub fn add_json(&self, v: &mut Value) {
        let (me, fmpy) = match &self.master {
            Master::CoSimulation {
                fmpy_compatible, ..
            } => (None, *fmpy_compatible),
            Master::ModelExchange { rtol, atol, stats } => (Some((rtol, atol, stats)), false),
        };
        let cs = match &self.master {
            Master::CoSimulation {
                scheme,
                order,
                extrapolation,
                ..
            } => Some((scheme, order, extrapolation)),
            Master::ModelExchange { .. } => None,
        };
        let stats = me.map(|(_, _, st)| {
            json!({"states": st.states, "event_indicators": st.event_indicators,
                   "accepted_steps": st.accepted_steps, "rejected_steps": st.rejected_steps,
                   "rhs_evaluations": st.rhs_evaluations, "events": st.events})
        });
        for (k, x) in [
            ("interface", json!(if me.is_some() { "me" } else { "cs" })),
            ("track", json!(self.track.unwrap_or("none"))),
            ("rtol", json!(me.map(|m| m.0))),
            ("atol", json!(me.and_then(|m| *m.1))),
            ("wall_time_s", json!(self.wall)),
            ("me_stats", json!(stats)),
            ("speed_kmh", json!(self.speed_kmh)),
            ("step", json!(self.step)),
            ("scheme", json!(cs.map(|c| c.0))),
            ("order", json!(cs.map(|c| c.1))),
            ("extrapolation", json!(cs.map(|c| c.2))),
            ("fmpy_compatible", json!(fmpy)),
            ("t_end", json!(self.t_end)),
            ("steps", json!(self.steps)),
            ("warnings", json!(self.warnings)),
            (
                "coach_length_m",
                json!((self.coaches > 1).then_some(self.coach_length)),
            ),
        ] {
            v[k] = x;
        }
    }
}

impl PassageRun<'_> {
    /// The summary of the run's `outcome` for coaches of `vehicle` over `bridge`.
    pub fn report<'a>(
        &self,
        outcome: &'a PassageOutcome,
        vehicle: &'a Params,
        bridge: &'a BridgeParams,
    ) -> PassageReport<'a> {
        let (column, source) = self.master.column_and_source();
        PassageReport {
            figures: &outcome.figures,
            coarse: outcome.coarse.as_ref(),
            reference: outcome.reference.as_ref(),
            errors: outcome.errors.as_ref(),
            en: &outcome.en,
            bridge,
            vehicle,
            speed: self.speed_kmh / 3.6,
            coaches: self.coaches,
            column,
            source,
        }
    }
}

/// The figures of a computed passage with what its summary compares them with.
#[derive(Debug, Clone, PartialEq)]
pub struct PassageOutcome {
    /// The passage's figures up to its end time.
    pub figures: PassageFigures,
    /// The same passage's figures at twice the step, for the step-doubling estimate.
    pub coarse: Option<PassageFigures>,
    /// The monolithic reference's figures on the same grid.
    pub reference: Option<PassageFigures>,
    /// The time series' errors against the reference.
    pub errors: Option<ReferenceErrors>,
    /// The EN checks of `figures`.
    pub en: EnChecks,
}

impl PassageOutcome {
    /// The figures of the signals `sig` of `train` (coaches of `vehicle`) over `bridge` up
    /// to `t_end`, with the coarse run's figures and the reference passage (on the same
    /// grid) if any, its figures and the errors against it, and the EN checks.
    pub fn new(
        vehicle: &Params,
        bridge: &BridgeParams,
        train: &Train,
        sig: &PassageSignals,
        t_end: f64,
        coarse: Option<PassageFigures>,
        reference: Option<&TrainPassage>,
    ) -> Result<PassageOutcome, PassageError> {
        let errors = reference
            .map(|p| ReferenceErrors::between(sig, p))
            .transpose()?;
        let figures = PassageFigures::of_signals(sig, t_end);
        Ok(PassageOutcome {
            en: EnChecks::new(vehicle, bridge, train, &figures)?,
            figures,
            coarse,
            reference: reference.map(|p| PassageFigures::of_train(p, sig.time.len())),
            errors,
        })
    }
}

/// The line below a summary when steps returned a warning: how many, the first's time and
/// component, in the words of the FMI edition (`fmi2Warning`, `fmi3Warning`).
pub fn warnings_line(count: usize, first_time: f64, component: &str, edition: u8) -> String {
    format!(
        "{count} steps returned fmi{edition}Warning (first at t = {first_time} s, {component})\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::preset;

    fn options() -> RunOptions {
        RunOptions {
            speed_kmh: 200.0,
            step: 1e-4,
            x_start: -1.0,
            t_end: None,
            coaches: 1,
            coach_length: 26.4,
            monolithic: false,
            sweep: false,
            model_exchange: false,
            rtol: 1e-8,
            fmpy_compatible: false,
            jacobi_held: false,
            output_derivatives: false,
            reference: false,
            track: false,
        }
    }

    fn refused(o: &RunOptions, p: &Params) -> String {
        match o.end_time(p, &BridgeParams::default()) {
            Err(e) => e.to_string(),
            Ok(_) => o.computation(p).unwrap_err().to_string(),
        }
    }

    #[test]
    fn the_end_time_is_a_whole_number_of_steps() {
        let p = preset("seed001").unwrap();
        let b = BridgeParams::default();
        let o = options();
        let t = o.end_time(&p, &b).unwrap();
        let default = train_end_time(&p, &b, &o.train(), 200.0 / 3.6, -1.0);
        assert!(t >= default && t - default < 1e-4, "{t} vs {default}");
        assert!(((t / 1e-4) - (t / 1e-4).round()).abs() < 1e-6);
        let given = RunOptions {
            t_end: Some(0.5),
            step: 0.3,
            ..options()
        };
        assert!((given.end_time(&p, &b).unwrap() - 0.6).abs() < 1e-12);
        assert_eq!(o.computation(&p).unwrap(), Computation::CoSimulation);
    }

    #[test]
    fn what_computes_the_passage() {
        let p = preset("seed001").unwrap();
        let with = |f: &dyn Fn(&mut RunOptions)| {
            let mut o = options();
            f(&mut o);
            o.computation(&p)
        };
        assert_eq!(
            with(&|o| o.model_exchange = true).unwrap(),
            Computation::ModelExchange
        );
        assert_eq!(
            with(&|o| o.monolithic = true).unwrap(),
            Computation::Monolithic
        );
        assert_eq!(with(&|o| o.sweep = true).unwrap(), Computation::Sweep);
        let train_sweep = with(&|o| {
            o.sweep = true;
            o.coaches = 40;
        });
        assert_eq!(train_sweep.unwrap(), Computation::Sweep);
        assert_eq!(
            with(&|o| o.coaches = 16).unwrap(),
            Computation::CoSimulation
        );
    }

    #[test]
    fn bad_combinations_are_refused_with_the_options_named() {
        let p = preset("seed001").unwrap();
        type Change<'a> = &'a dyn Fn(&mut RunOptions);
        let cases: [(Change, &str); 12] = [
            (
                &|o| o.speed_kmh = 0.0,
                "--speed-kmh must be positive, got 0",
            ),
            (&|o| o.step = f64::NAN, "--step must be positive, got NaN"),
            (&|o| o.x_start = f64::INFINITY, "--x-start must be a number"),
            (
                &|o| o.t_end = Some(-1.0),
                "--t-end must be positive, got -1",
            ),
            (
                &|o| o.fmpy_compatible = true,
                "--fmpy-compatible reproduces fmpy's master",
            ),
            (
                &|o| o.coaches = 65,
                "--coaches must be between 1 and 64, got 65",
            ),
            (
                &|o| o.coaches = 17,
                "--coaches 17: the bridge FMU carries at most 64 loads",
            ),
            (
                &|o| {
                    o.coaches = 2;
                    o.coach_length = 10.0
                },
                "--coach-length must exceed the coach's wheelset spread",
            ),
            (
                &|o| {
                    o.monolithic = true;
                    o.reference = true
                },
                "--monolithic (and --sweep with --coaches N > 1) runs the monolithic model only",
            ),
            (
                &|o| {
                    o.sweep = true;
                    o.t_end = Some(1.0)
                },
                "--sweep runs co-simulated passages of the default length",
            ),
            (
                &|o| {
                    o.model_exchange = true;
                    o.output_derivatives = true
                },
                "--fmpy-compatible and --output-derivatives are co-simulation options",
            ),
            (
                &|o| {
                    o.track = true;
                    o.fmpy_compatible = true;
                    o.jacobi_held = true
                },
                "--fmpy-compatible starts every connection at 0",
            ),
        ];
        for (change, message) in cases {
            let mut o = options();
            change(&mut o);
            let e = refused(&o, &p);
            assert!(
                e.starts_with(message),
                "{e:?} does not start with {message:?}"
            );
        }
        for track in [
            RunOptions {
                track: true,
                model_exchange: true,
                ..options()
            },
            RunOptions {
                track: true,
                monolithic: true,
                sweep: true,
                ..options()
            },
        ] {
            assert!(refused(&track, &p).starts_with("--track runs co-simulated"));
        }
        let cosim_on_track = RunOptions {
            track: true,
            ..options()
        };
        assert_eq!(
            cosim_on_track.computation(&p).unwrap(),
            Computation::CoSimulation
        );
        let on_track = RunOptions {
            track: true,
            monolithic: true,
            ..options()
        };
        assert_eq!(on_track.computation(&p).unwrap(), Computation::Monolithic);
        let me = RunOptions {
            model_exchange: true,
            rtol: 1.0,
            ..options()
        };
        assert_eq!(refused(&me, &p), "--rtol must be in (0, 1), got 1");
    }

    #[test]
    fn titles_headers_and_json_keys() {
        let cs = PassageRun {
            speed_kmh: 200.0,
            step: 1e-4,
            t_end: 2.0,
            steps: 20000,
            warnings: 0,
            wall: 1.5,
            coaches: 3,
            coach_length: 26.4,
            track: None,
            master: Master::CoSimulation {
                scheme: "gauss-seidel",
                gauss_seidel: true,
                order: "bridge-first",
                extrapolation: "linear",
                held_fmi3: false,
                fmpy_compatible: true,
            },
        };
        assert_eq!(
            cs.title(),
            "Train–bridge (3 coaches of d = 26.4 m: 3 vehicle FMU instances, bridge n_loads = \
             12), 200 km/h: gauss-seidel (bridge-first)/linear, h = 0.1 ms"
        );
        assert!(cs
            .header("v.fmu", "b.fmu")
            .ends_with("\nv.fmu + b.fmu: 20000 steps to t = 2.0000 s (fmpy-compatible start)\n"));
        let mut v = json!({});
        cs.add_json(&mut v);
        assert_eq!(v["interface"], "cs");
        assert_eq!(v["order"], "bridge-first");
        assert_eq!(v["coach_length_m"], 26.4);
        assert!(v["rtol"].is_null() && v["me_stats"].is_null());
        let stats = SolverStats {
            states: 40,
            event_indicators: 4,
            accepted_steps: 100,
            rejected_steps: 2,
            rhs_evaluations: 1200,
            events: 0,
        };
        let me = PassageRun {
            coaches: 1,
            track: None,
            master: Master::ModelExchange {
                rtol: 1e-8,
                atol: None,
                stats,
            },
            ..cs
        };
        assert_eq!(
            me.title(),
            "Vehicle–bridge, 200 km/h: Model Exchange (DOP853, rtol = 1e-8, atol = rtol × \
             nominal), output every 0.1 ms"
        );
        let h = me.header("v.fmu", "b.fmu");
        assert!(
            h.contains(": 20000 output points to t = 2.0000 s\nDOP853: 40 states, 100 accepted")
        );
        let mut v = json!({});
        me.add_json(&mut v);
        assert_eq!(
            (v["interface"].as_str(), v["rtol"].as_f64()),
            (Some("me"), Some(1e-8))
        );
        assert_eq!(v["me_stats"]["rhs_evaluations"], 1200);
        assert!(v["scheme"].is_null() && v["coach_length_m"].is_null());
        assert_eq!(me.master.column_and_source(), ("ME", "Model-Exchange"));
        let p = preset("seed001").unwrap();
        let b = BridgeParams::default();
        let train = Train {
            coaches: 2,
            coach_length: 26.4,
        };
        let t = crate::passage::reference_passage(
            &p,
            &b,
            &train,
            &crate::passage::grid_spec(200.0 / 3.6, -1.0, 1.0, 1e-3, None),
        )
        .unwrap();
        let sampled = crate::passage::SampledPassage::of_train(&t);
        let sig = sampled.signals();
        let o = PassageOutcome::new(&p, &b, &train, &sig, 1.0, None, Some(&t)).unwrap();
        assert_eq!(o.figures, PassageFigures::of_signals(&sig, 1.0));
        assert_eq!(
            o.reference,
            Some(PassageFigures::of_train(&t, t.time.len()))
        );
        assert_eq!(o.errors.as_ref().unwrap().z_midspan, 0.0);
        let r = PassageRun {
            coaches: 2,
            ..cs.clone()
        }
        .report(&o, &p, &b);
        assert_eq!(
            (r.column, r.source, r.coaches),
            ("co-sim", "co-simulation", 2)
        );
        assert!((r.speed - 200.0 / 3.6).abs() < 1e-12);
        assert_eq!(
            warnings_line(3, 0.5, "vehicle", 2),
            "3 steps returned fmi2Warning (first at t = 0.5 s, vehicle)\n"
        );
    }
}
