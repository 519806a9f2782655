//! The unit tests' handle on one FMU instance through the exported C functions, for either
//! model (`fmi2Instantiate` picks it by the GUID). Each model's tests add their own
//! constructor and accessor to the instance behind it.

use super::component::Component;
use super::functions::*;
use super::types::fmi2Status::*;
use super::types::*;
use crate::fmu::base::{Core, Mode};
use crate::fmu::registry::Model;
use std::ffi::CString;
use std::ptr::null;

/// An instance, freed on drop.
pub(crate) struct TestFmu(pub(crate) fmi2Component);

impl TestFmu {
    /// `fmi2Instantiate` (Co-Simulation, no callbacks) with this name and GUID.
    pub(crate) fn with_guid(name: &str, guid: &str) -> TestFmu {
        Self::with_guid_and_type(name, guid, fmi2Type::fmi2CoSimulation)
    }

    /// `fmi2Instantiate` (Model Exchange, no callbacks) with this name and GUID.
    pub(crate) fn me_with_guid(name: &str, guid: &str) -> TestFmu {
        Self::with_guid_and_type(name, guid, fmi2Type::fmi2ModelExchange)
    }

    fn with_guid_and_type(name: &str, guid: &str, ty: fmi2Type) -> TestFmu {
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        let cb = fmi2CallbackFunctions::NONE;
        // SAFETY: valid strings and callbacks for the duration of the call.
        let c = unsafe { fmi2Instantiate(name.as_ptr(), ty, guid.as_ptr(), null(), &cb, 0, 0) };
        assert!(!c.is_null());
        TestFmu(c)
    }

    /// The model behind the component.
    pub(crate) fn model(&self) -> &Model {
        // SAFETY: the component is alive while self is, and no call is running.
        unsafe { &(*(self.0 as *const Component)).model }
    }

    /// The shared core (state machine, log) of either model.
    pub(crate) fn core(&self) -> &Core {
        self.model().slave_ref().core()
    }

    pub(crate) fn state(&self) -> Mode {
        self.core().state()
    }

    pub(crate) fn last_log(&self) -> String {
        self.core()
            .log_records()
            .last()
            .map(|r| r.message.clone())
            .unwrap_or_default()
    }

    pub(crate) fn logged(&self, needle: &str) -> bool {
        self.core()
            .log_records()
            .iter()
            .any(|r| r.message.contains(needle))
    }

    pub(crate) fn set_real(&self, vr: &[u32], v: &[f64]) -> fmi2Status {
        // SAFETY: arrays of equal length.
        unsafe { fmi2SetReal(self.0, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }

    pub(crate) fn get_real(&self, vr: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut v = vec![0.0; vr.len()];
        // SAFETY: arrays of equal length.
        let s = unsafe { fmi2GetReal(self.0, vr.as_ptr(), vr.len(), v.as_mut_ptr()) };
        (s, v)
    }

    pub(crate) fn real(&self, vr: u32) -> f64 {
        let (s, v) = self.get_real(&[vr]);
        assert_eq!(s, fmi2OK, "{}", self.last_log());
        v[0]
    }

    pub(crate) fn set_int(&self, vr: u32, v: i32) -> fmi2Status {
        // SAFETY: one-element arrays.
        unsafe { fmi2SetInteger(self.0, &vr, 1, &v) }
    }

    pub(crate) fn set_ders(&self, vr: &[u32], d: &[f64]) -> fmi2Status {
        self.set_ders_of_order(vr, 1, d)
    }

    pub(crate) fn set_ders_of_order(&self, vr: &[u32], order: i32, d: &[f64]) -> fmi2Status {
        let order = vec![order; vr.len()];
        // SAFETY: arrays of equal length.
        unsafe {
            fmi2SetRealInputDerivatives(self.0, vr.as_ptr(), vr.len(), order.as_ptr(), d.as_ptr())
        }
    }

    pub(crate) fn setup(&self, t0: f64) -> fmi2Status {
        // SAFETY: valid component.
        unsafe { fmi2SetupExperiment(self.0, 0, 0.0, t0, 0, 0.0) }
    }

    pub(crate) fn enter(&self) -> fmi2Status {
        // SAFETY: valid component.
        unsafe { fmi2EnterInitializationMode(self.0) }
    }

    pub(crate) fn exit(&self) -> fmi2Status {
        // SAFETY: valid component.
        unsafe { fmi2ExitInitializationMode(self.0) }
    }

    pub(crate) fn init(&self) {
        assert_eq!(self.setup(0.0), fmi2OK);
        assert_eq!(self.enter(), fmi2OK);
        assert_eq!(self.exit(), fmi2OK, "{}", self.last_log());
    }

    pub(crate) fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: valid component.
        unsafe { fmi2DoStep(self.0, t, h, 0) }
    }

    pub(crate) fn reset(&self) -> fmi2Status {
        // SAFETY: valid component.
        unsafe { fmi2Reset(self.0) }
    }

    pub(crate) fn get_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: valid component and state pointer.
        unsafe { fmi2GetFMUstate(self.0, state) }
    }

    pub(crate) fn set_state(&self, state: fmi2FMUstate) -> fmi2Status {
        // SAFETY: valid component; state made by this library.
        unsafe { fmi2SetFMUstate(self.0, state) }
    }

    pub(crate) fn free_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: valid component; state made by this library or NULL.
        unsafe { fmi2FreeFMUstate(self.0, state) }
    }

    pub(crate) fn serialize(&self, state: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        // SAFETY: valid component, state and size pointer.
        let s = unsafe { fmi2SerializedFMUstateSize(self.0, state, &mut size) };
        assert_eq!(s, fmi2OK);
        let mut blob = vec![0u8; size];
        // SAFETY: blob holds size bytes.
        let s = unsafe {
            fmi2SerializeFMUstate(self.0, state, blob.as_mut_ptr() as *mut fmi2Byte, size)
        };
        assert_eq!(s, fmi2OK);
        blob
    }

    pub(crate) fn deserialize(&self, blob: &[u8], state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: blob holds blob.len() bytes; state is NULL or ours.
        unsafe {
            fmi2DeSerializeFMUstate(self.0, blob.as_ptr() as *const fmi2Byte, blob.len(), state)
        }
    }

    /// `fmi2GetRealOutputDerivatives` with one order for all.
    pub(crate) fn output_ders(&self, vr: &[u32], order: i32) -> (fmi2Status, Vec<f64>) {
        let orders = vec![order; vr.len()];
        let mut v = vec![f64::NAN; vr.len()];
        // SAFETY: arrays of equal length.
        let s = unsafe {
            fmi2GetRealOutputDerivatives(
                self.0,
                vr.as_ptr(),
                vr.len(),
                orders.as_ptr(),
                v.as_mut_ptr(),
            )
        };
        (s, v)
    }

    /// The exact first and second output derivatives of `outs` after one step t → t + h
    /// against central differences of the outputs themselves: the step is redone from the
    /// state at t (restored) with the same inputs (`set_inputs(self, t)`: values and
    /// derivatives) over h ± δ and h ± 2δ, which continues the same trajectory (the input
    /// polynomial of the step extends past its end), and the differences are Richardson-
    /// extrapolated (error O(δ⁴)). With `max_substep`, each redone step is split into steps of
    /// at most that length: the internal generator's input over a step is fitted to the
    /// step's ends, so one longer step is not the same trajectory, while substeps of 10 µs
    /// follow the generator's own signal (their error is below 10⁻⁹). Returns, per order, the largest relative error
    /// |exact − FD| / max(|exact|, |FD|) over the outputs whose derivative stands above the
    /// differences' rounding noise (1e-12·|y|/δ^order, 100 times over), and how many those
    /// were. Leaves the instance at t + h.
    pub(crate) fn derivative_errors(
        &self,
        t: f64,
        h: f64,
        delta: f64,
        set_inputs: &dyn Fn(&TestFmu, f64),
        outs: &[u32],
        max_substep: Option<f64>,
    ) -> [(f64, usize); 2] {
        let mut s0: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(self.get_state(&mut s0), fmi2OK);
        let run = |dt: f64| -> Vec<f64> {
            assert_eq!(self.set_state(s0), fmi2OK);
            set_inputs(self, t);
            let n = max_substep.map_or(1, |m| ((h + dt) / m).ceil() as usize);
            let hs = (h + dt) / n as f64;
            for k in 0..n {
                let st = self.step(t + k as f64 * hs, hs);
                assert!(matches!(st, fmi2OK | fmi2Warning), "{}", self.last_log());
            }
            let (st, y) = self.get_real(outs);
            assert_eq!(st, fmi2OK);
            y
        };
        let ys: Vec<Vec<f64>> = [-2.0, -1.0, 1.0, 2.0, 0.0]
            .iter()
            .map(|k| run(k * delta))
            .collect();
        let (st1, d1) = self.output_ders(outs, 1);
        let (st2, d2) = self.output_ders(outs, 2);
        assert_eq!((st1, st2), (fmi2OK, fmi2OK), "{}", self.last_log());
        self.free_state(&mut s0);
        let mut worst = [(0.0f64, 0usize); 2];
        for i in 0..outs.len() {
            let (m2, m1, p1, p2, y0) = (ys[0][i], ys[1][i], ys[2][i], ys[3][i], ys[4][i]);
            let c1 = |d: f64, m: f64, p: f64| (p - m) / (2.0 * d);
            let c2 = |d: f64, m: f64, p: f64| (p - 2.0 * y0 + m) / (d * d);
            let fd1 = (4.0 * c1(delta, m1, p1) - c1(2.0 * delta, m2, p2)) / 3.0;
            let fd2 = (4.0 * c2(delta, m1, p1) - c2(2.0 * delta, m2, p2)) / 3.0;
            let size = [m2, m1, p1, p2, y0]
                .iter()
                .fold(0.0f64, |a, y| a.max(y.abs()));
            for (k, (exact, fd)) in [(d1[i], fd1), (d2[i], fd2)].into_iter().enumerate() {
                let noise = 1e-12 * size / delta.powi(k as i32 + 1);
                let scale = exact.abs().max(fd.abs());
                if scale > 100.0 * noise {
                    worst[k].0 = worst[k].0.max((exact - fd).abs() / scale);
                    worst[k].1 += 1;
                } else {
                    // Below the noise the exact value must be small too.
                    assert!(exact.abs() <= 1000.0 * noise, "output {i}: {exact} vs {fd}");
                }
            }
        }
        worst
    }

    /// `fmi2SetupExperiment(t = 0)` and `fmi2EnterInitializationMode`, both fmi2OK.
    pub(crate) fn setup_enter(&self) {
        assert_eq!(self.setup(0.0), fmi2OK);
        assert_eq!(self.enter(), fmi2OK);
    }
}

/// Model Exchange calls.
impl TestFmu {
    pub(crate) fn set_time(&self, t: f64) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmi2SetTime(self.0, t) }
    }

    pub(crate) fn set_states(&self, x: &[f64]) -> fmi2Status {
        // SAFETY: live instance; `x` has x.len() values.
        unsafe { fmi2SetContinuousStates(self.0, x.as_ptr(), x.len()) }
    }

    pub(crate) fn states(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        // SAFETY: live instance; `x` has n writable values.
        let s = unsafe { fmi2GetContinuousStates(self.0, x.as_mut_ptr(), n) };
        (s, x)
    }

    pub(crate) fn derivatives(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        // SAFETY: live instance; `x` has n writable values.
        let s = unsafe { fmi2GetDerivatives(self.0, x.as_mut_ptr(), n) };
        (s, x)
    }

    pub(crate) fn nominals(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        // SAFETY: live instance; `x` has n writable values.
        let s = unsafe { fmi2GetNominalsOfContinuousStates(self.0, x.as_mut_ptr(), n) };
        (s, x)
    }

    pub(crate) fn event_indicators(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        let mut x = vec![f64::NAN; n];
        // SAFETY: live instance; `x` has n writable values.
        let s = unsafe { fmi2GetEventIndicators(self.0, x.as_mut_ptr(), n) };
        (s, x)
    }

    pub(crate) fn enter_event_mode(&self) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmi2EnterEventMode(self.0) }
    }

    pub(crate) fn new_discrete_states(&self) -> (fmi2Status, fmi2EventInfo) {
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: 7,
            terminateSimulation: 7,
            nominalsOfContinuousStatesChanged: 7,
            valuesOfContinuousStatesChanged: 7,
            nextEventTimeDefined: 7,
            nextEventTime: f64::NAN,
        };
        // SAFETY: live instance; `info` is writable.
        let s = unsafe { fmi2NewDiscreteStates(self.0, &mut info) };
        (s, info)
    }

    pub(crate) fn enter_continuous_time_mode(&self) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmi2EnterContinuousTimeMode(self.0) }
    }

    pub(crate) fn completed_integrator_step(&self) -> (fmi2Status, bool, bool) {
        let (mut e, mut t) = (7, 7);
        // SAFETY: live instance; the flags are writable.
        let s = unsafe { fmi2CompletedIntegratorStep(self.0, fmi2True, &mut e, &mut t) };
        (s, e != fmi2False, t != fmi2False)
    }

    /// Initialisation and the first event iteration: setup, enter, exit, new discrete states,
    /// enter continuous-time mode.
    pub(crate) fn me_init(&self) {
        self.setup_enter();
        assert_eq!(self.exit(), fmi2OK, "{}", self.last_log());
        assert_eq!(self.state(), Mode::EventMode);
        let (s, info) = self.new_discrete_states();
        assert_eq!(s, fmi2OK);
        assert_eq!(info.newDiscreteStatesNeeded, fmi2False);
        assert_eq!(info.nextEventTimeDefined, fmi2False);
        assert_eq!(self.enter_continuous_time_mode(), fmi2OK);
    }

    pub(crate) fn directional(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv: &[f64],
    ) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; unknowns.len()];
        // SAFETY: live instance; arrays of the stated lengths.
        let s = unsafe {
            fmi2GetDirectionalDerivative(
                self.0,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        (s, out)
    }
}

impl Drop for TestFmu {
    fn drop(&mut self) {
        // SAFETY: made by fmi2Instantiate, freed once.
        unsafe { fmi2FreeInstance(self.0) }
    }
}
