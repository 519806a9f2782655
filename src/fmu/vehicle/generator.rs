//! The internal irregularity source (`irregularity_source = 1`): one seeded realisation of a
//! track spectrum ([`crate::ride::synthesis::IrregularityGenerator`]), passed at speed V, seen
//! by wheelset j at track position V·t + s_j.

use crate::ride::synthesis::{IrregularityGenerator, SynthesisBand};
use crate::ride::TrackSpectrum;

/// A realisation of the track profile, ready for allocation-free evaluation.
#[derive(Debug, Clone)]
pub(crate) struct Generator {
    inner: IrregularityGenerator,
}

impl Generator {
    /// Builds the realisation of spectrum `name` at speed `speed` (m/s) with `lines` cosines in
    /// the band `f_min`…`f_max` (Hz at that speed, log-spaced sub-bands). Errors are the ride
    /// module's messages.
    pub(crate) fn new(
        name: &str,
        speed: f64,
        seed: u64,
        f_min: f64,
        f_max: f64,
        lines: usize,
    ) -> Result<Self, String> {
        let spectrum = TrackSpectrum::by_name(name).map_err(|e| format!("spectrum: {e}"))?;
        let band = SynthesisBand::frequency_hz(f_min, f_max, lines);
        let inner = IrregularityGenerator::new(&spectrum, speed, seed, band)
            .map_err(|e| format!("internal irregularity generator: {e}"))?;
        Ok(Self { inner })
    }

    /// η (m) and dη/dt = V·dη/dx (m/s) under a wheelset at `s` (m, positive forwards) at time
    /// `t` (s). No allocation.
    #[inline]
    pub(crate) fn eval_time(&self, t: f64, s: f64) -> (f64, f64) {
        self.inner.eval_time(t, s)
    }

    /// [η, η̇, η̈, η⃛] under a wheelset at `s` (m) at time `t` (s).
    pub(crate) fn jet(&self, t: f64, s: f64) -> [f64; 4] {
        self.inner.eval_time_jet(t, s)
    }
}
