//! How a RailBridge instance fills an FMU state ([`Snapshot`]) and restores one: the
//! call-sequence state, parameters, times, inputs, the modal state and what the output
//! derivatives need, and the track layer's state.

use super::instance::{Instance, Simulation, LAYER_NEEDS_CS};
use super::snapshot::Snapshot;
use super::variables::LAYER_OFF;
use crate::bridge::MAX_LOADS;
use crate::fmu::base::{fail, Mode, Res, Status};

/// An instance's FMU states: filled from it and restored into it.
impl Instance {
    pub(super) fn fill_snapshot(&mut self, s: &mut Snapshot) -> Res {
        self.core.trace(format_args!("@GetFMUstate()"));
        s.variant = self.variant;
        s.machine = self.core.state;
        s.settings = self.settings;
        s.start_time = self.core.start_time;
        s.time = self.core.time;
        s.io = self.io;
        s.eta = self.eta;
        s.outputs = self.outputs;
        s.q.clear();
        s.p_end.clear();
        s.pdot.clear();
        s.layer.clear();
        (s.x_end, s.x_rate, s.x_acc) = ([0.0; MAX_LOADS], [0.0; MAX_LOADS], [0.0; MAX_LOADS]);
        // In Error the modal state is kept if there is a span of these parameters: it is the
        // one the instance had when the call failed (failing calls leave it unchanged).
        if self.core.state.has_model_state() {
            if let Some(sim) = self
                .sim
                .as_ref()
                .filter(|sim| sim.settings == self.settings)
            {
                s.q.extend_from_slice(&sim.q);
                s.x_end = sim.x_end;
                s.x_rate = sim.x_rate;
                s.x_acc = sim.x_acc;
                s.p_end.extend_from_slice(&sim.p_end);
                s.pdot.extend_from_slice(&sim.pdot);
                if let Some(layer) = sim.layer.as_deref() {
                    s.layer.extend(layer.state());
                }
            }
        }
        Ok(Status::Ok)
    }

    /// `SetFMUstate`: the snapshot's parameters are adopted whatever this instance's own
    /// are (the span is rebuilt from them when they differ); a state taken after
    /// initialisation brings its modal state, one taken in Error restores into Error (for
    /// debugging). A snapshot whose parameters do not build a span (a crafted blob) or whose
    /// state does not fit it is refused, and the instance's data are left as they were.
    pub(super) fn restore_snapshot(&mut self, s: &Snapshot) -> Res {
        if s.variant != self.variant {
            let (other, own) = (
                s.variant.model_identifier(),
                self.variant.model_identifier(),
            );
            return self.core.foreign_state(other, own);
        }
        let with_model = self.core.snapshot_has_model(s.machine, !s.q.is_empty())?;
        if s.settings.track_layer != LAYER_OFF
            && self.core.interface() == crate::fmu::base::Interface::ModelExchange
        {
            return Err(fail!(
                self.core,
                "@SetFMUstate: the FMU state has track_layer = {}: {LAYER_NEEDS_CS}",
                s.settings.track_layer
            ));
        }
        if self.settings != s.settings {
            let diff = s.settings.first_difference(&self.settings);
            self.core.trace_adopted_parameters(&diff);
        }
        // Build the snapshot's span (unless this instance has it already) before anything
        // changes, so that a refusal leaves the instance's data as they were.
        if with_model {
            let reuse = self
                .sim
                .as_ref()
                .is_some_and(|sim| sim.settings == s.settings);
            let mut built = None;
            if !reuse {
                match Simulation::build(&s.settings) {
                    Ok(sim) => built = Some(Box::new(sim)),
                    Err(msg) => {
                        return Err(fail!(
                            self.core,
                            "@SetFMUstate: the FMU state's parameters do not build a span: {msg}"
                        ))
                    }
                }
            }
            let n = built
                .as_ref()
                .or(self.sim.as_ref())
                .map_or(0, |sim| sim.q.len());
            if n != s.q.len() {
                let len = s.q.len();
                return Err(fail!(
                    self.core,
                    "@SetFMUstate: the FMU state has {len} state variables, the model {n}"
                ));
            }
            let n_layer = built
                .as_ref()
                .or(self.sim.as_ref())
                .and_then(|sim| sim.layer.as_ref())
                .map_or(0, |l| l.state_len());
            let h_ok = !s.layer.last().is_some_and(|h| !(h.is_finite() && *h > 0.0));
            if n_layer != s.layer.len() || !h_ok {
                let len = s.layer.len();
                return Err(fail!(
                    self.core,
                    "@SetFMUstate: the FMU state has {len} track layer numbers (its internal \
                     step last), the model {n_layer}, or a step that is not positive"
                ));
            }
            if built.is_some() {
                self.sim = built;
            }
            if let Some(sim) = self.sim.as_mut() {
                sim.q.copy_from_slice(&s.q);
                sim.p_end.copy_from_slice(&s.p_end);
                sim.pdot.copy_from_slice(&s.pdot);
                (sim.x_end, sim.x_rate, sim.x_acc) = (s.x_end, s.x_rate, s.x_acc);
                if let Some(layer) = sim.layer.as_mut() {
                    if let Err(msg) = layer.set_state(&s.layer) {
                        return Err(fail!(self.core, "@SetFMUstate: {msg}"));
                    }
                }
            }
        } else if s.machine == Mode::Error {
            self.sim = None;
        }
        self.settings = s.settings;
        self.core.adopt(s.machine, s.start_time, s.time);
        self.io = s.io;
        self.eta = s.eta;
        self.outputs = s.outputs;
        self.stale = true;
        self.point_here();
        Ok(Status::Ok)
    }
}
