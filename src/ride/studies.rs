//! Parameter studies of ride comfort (seed 001 Figs 6–9, 003 Figs 7–8, 004 chapter 6): the
//! computations, returned as plain numbers; `railvib study` writes them as CSV and SVG.
//!
//! # Damping ratios used as study variables
//!
//! * Secondary suspension (004 eq 11): ξ_s = 4c_zc / (2·√(4k_zc·m_c)), with 4c_zc and 4k_zc
//!   the whole vehicle's totals. In this crate's parameters (`c_zc`, `k_zc` are per bogie, the
//!   seeds' 2c_zc and 2k_zc) that is ξ_s = 2·c_zc/(2·√(2·k_zc·m_c)) = c_zc/√(2·k_zc·m_c) —
//!   equally, one bogie's 2c_zc over 2√(2k_zc·m_c/2): the damping ratio of the carbody
//!   bouncing on its secondary suspension. The thesis preset has ξ_s = 0.12 (004 §5).
//! * Equipment mounts (003 eq 30): ζ_ze = 4c_ze/(2·√(4k_ze·m_e)) with both mounts' totals; in
//!   parameters (`c_ze`, `k_ze` per mount) ζ_ze = c_ze/√(2·k_ze·m_e).

use super::response::{IntegrationOptions, RandomResponse, RideResult, STANDARD_POINTS};
use super::{Result, RideError, TrackSpectrum};
use crate::linear::frf::{Excitation, Frf};
use crate::model::{CarbodyPoint, Model, TrackModel};
use crate::params::Params;

/// What every ride study shares: the track spectrum and the integration settings.
#[derive(Debug, Clone, PartialEq)]
pub struct StudySettings {
    /// Track irregularity spectrum.
    pub spectrum: TrackSpectrum,
    /// Band and tolerance of the frequency-domain integration.
    pub integration: IntegrationOptions,
}

impl StudySettings {
    /// ORE B176 low irregularity (vertical, A = 4.032e-7 m²·rad/m), default integration.
    pub fn ore_b176_low() -> Self {
        StudySettings {
            spectrum: TrackSpectrum::by_name("ore-b176-low").expect("known spectrum"),
            integration: IntegrationOptions::default(),
        }
    }
}

/// Builds a model, turning parameter errors into [`RideError::InvalidInput`].
pub fn build_model(params: &Params, track: TrackModel) -> Result<Model> {
    Model::build(params, track).map_err(|e| RideError::InvalidInput(e.to_string()))
}

/// Ride numbers at the centre, above bogie 1 and above bogie 2 for one case.
fn ride_at(model: &Model, speed_kmh: f64, settings: &StudySettings) -> Result<Vec<RideResult>> {
    let r = RandomResponse::new(model, &settings.spectrum, speed_kmh / 3.6, &STANDARD_POINTS)?
        .evaluate(&settings.integration)?;
    Ok(r.points)
}

/// One row of a speed sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedRow {
    /// Track model.
    pub track: TrackModel,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Centre, bogie 1, bogie 2.
    pub results: Vec<RideResult>,
}

/// RMS, Wz, N_MV, Wk at the three points versus speed, for each track model (001 Fig. 8).
/// `progress` is called once per case.
pub fn speed_sweep(
    params: &Params,
    tracks: &[TrackModel],
    speeds_kmh: &[f64],
    settings: &StudySettings,
    progress: &mut dyn FnMut(),
) -> Result<Vec<SpeedRow>> {
    let mut rows = Vec::with_capacity(tracks.len() * speeds_kmh.len());
    for &track in tracks {
        let model = build_model(params, track)?;
        for &v in speeds_kmh {
            rows.push(SpeedRow {
                track,
                speed_kmh: v,
                results: ride_at(&model, v, settings)?,
            });
            progress();
        }
    }
    Ok(rows)
}

/// A speed interval over which a quantity falls: from a local maximum to the next local
/// minimum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallingInterval {
    /// Start (local maximum), in the abscissa's unit.
    pub from: f64,
    /// End (next local minimum).
    pub to: f64,
    /// Value at the start.
    pub from_value: f64,
    /// Value at the end.
    pub to_value: f64,
}

impl FallingInterval {
    /// Relative drop (from − to)/from.
    pub fn drop(&self) -> f64 {
        (self.from_value - self.to_value) / self.from_value
    }
}

/// The intervals over which `y(x)` falls by at least `min_drop` (relative), x increasing.
pub fn falling_intervals(x: &[f64], y: &[f64], min_drop: f64) -> Vec<FallingInterval> {
    let n = x.len().min(y.len());
    let mut out = Vec::new();
    let mut i = 0;
    while i + 1 < n {
        // climb to a local maximum
        while i + 1 < n && y[i + 1] >= y[i] {
            i += 1;
        }
        let top = i;
        while i + 1 < n && y[i + 1] < y[i] {
            i += 1;
        }
        if i > top {
            let f = FallingInterval {
                from: x[top],
                to: x[i],
                from_value: y[top],
                to_value: y[i],
            };
            if f.drop() >= min_drop {
                out.push(f);
            }
        }
    }
    out
}

/// Secondary damping ratio ξ_s = c_zc/√(2·k_zc·m_c) (004 eq 11, see the
/// [module documentation](self)).
pub fn secondary_damping_ratio(p: &Params) -> f64 {
    p.c_zc / (2.0 * p.k_zc * p.m_c).sqrt()
}

/// Sets c_zc so that [`secondary_damping_ratio`] is `xi`.
pub fn set_secondary_damping_ratio(p: &mut Params, xi: f64) {
    p.c_zc = xi * (2.0 * p.k_zc * p.m_c).sqrt();
}

/// Equipment mount damping ratio ζ_ze = c_ze/√(2·k_ze·m_e) (003 eq 30).
pub fn equipment_damping_ratio(p: &Params) -> f64 {
    p.c_ze / (2.0 * p.k_ze * p.m_e).sqrt()
}

/// Sets c_ze so that [`equipment_damping_ratio`] is `zeta`.
pub fn set_equipment_damping_ratio(p: &mut Params, zeta: f64) {
    p.c_ze = zeta * (2.0 * p.k_ze * p.m_e).sqrt();
}

/// One row of a damping sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct DampingRow {
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Secondary damping ratio ξ_s.
    pub xi: f64,
    /// Centre, bogie 1, bogie 2.
    pub results: Vec<RideResult>,
}

/// Ride numbers versus the secondary damping ratio ξ_s at several speeds (004 Figs 5.9–5.10).
pub fn damping_sweep(
    params: &Params,
    track: TrackModel,
    speeds_kmh: &[f64],
    xis: &[f64],
    settings: &StudySettings,
    progress: &mut dyn FnMut(),
) -> Result<Vec<DampingRow>> {
    let mut rows = Vec::with_capacity(speeds_kmh.len() * xis.len());
    for &xi in xis {
        let mut p = params.clone();
        set_secondary_damping_ratio(&mut p, xi);
        let model = build_model(&p, track)?;
        for &v in speeds_kmh {
            rows.push(DampingRow {
                speed_kmh: v,
                xi,
                results: ride_at(&model, v, settings)?,
            });
            progress();
        }
    }
    rows.sort_by(|a, b| {
        a.speed_kmh
            .total_cmp(&b.speed_kmh)
            .then(a.xi.total_cmp(&b.xi))
    });
    Ok(rows)
}

/// The minimum of a sampled curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Minimum {
    /// Abscissa of the minimum (refined by a parabola through the lowest sample and its
    /// neighbours when it is interior).
    pub x: f64,
    /// Value there.
    pub y: f64,
    /// False when the lowest sample is at either end of the range.
    pub interior: bool,
}

/// The minimum of y(x) (x increasing, at least one point).
pub fn minimum(x: &[f64], y: &[f64]) -> Minimum {
    let n = x.len().min(y.len());
    let k = (0..n).fold(0, |b, i| if y[i] < y[b] { i } else { b });
    if k == 0 || k + 1 >= n {
        return Minimum {
            x: x[k],
            y: y[k],
            interior: false,
        };
    }
    let (x0, x1, x2) = (x[k - 1], x[k], x[k + 1]);
    let (y0, y1, y2) = (y[k - 1], y[k], y[k + 1]);
    // vertex of the parabola through the three points
    let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
    let c = y1 - a * x1 * x1 - b * x1;
    if a > 0.0 {
        let xv = (-b / (2.0 * a)).clamp(x0, x2);
        Minimum {
            x: xv,
            y: a * xv * xv + b * xv + c,
            interior: true,
        }
    } else {
        Minimum {
            x: x1,
            y: y1,
            interior: true,
        }
    }
}

/// Linear interpolation of y(x) at `x0` between the samples that bracket it (`x`
/// increasing); NaN where `x0` is above the last sample (below the first it extrapolates the
/// first segment). E.g. a curve Wz(ξ_s) read at the preset's damping ratio.
pub fn interpolate(x: &[f64], y: &[f64], x0: f64) -> f64 {
    for i in 1..x.len() {
        if x0 <= x[i] {
            let t = (x0 - x[i - 1]) / (x[i] - x[i - 1]);
            return y[i - 1] + t * (y[i] - y[i - 1]);
        }
    }
    f64::NAN
}

/// Acceleration PSD (one-sided, (m/s²)²/Hz) at the centre, above bogie 1 and bogie 2 on a
/// frequency grid: `result[point][frequency]`.
pub fn psd_curves(
    model: &Model,
    spectrum: &TrackSpectrum,
    speed_kmh: f64,
    freqs_hz: &[f64],
) -> Result<Vec<Vec<f64>>> {
    Ok(RandomResponse::new(model, spectrum, speed_kmh / 3.6, &STANDARD_POINTS)?.psd_grid(freqs_hz))
}

/// Acceleration FRF magnitudes, (m/s²)/m, at the centre, above bogie 1 and bogie 2, with the
/// wheelset delays of `speed_kmh`: `result[point][frequency]`.
pub fn frf_curves(model: &Model, speed_kmh: f64, freqs_hz: &[f64]) -> Vec<Vec<f64>> {
    let frf = Frf::new(model);
    let exc = Excitation::Track {
        speed: speed_kmh / 3.6,
    };
    let c = frf.carbody(freqs_hz, exc);
    [c.centre, c.bogie1, c.bogie2]
        .iter()
        .map(|v| v.iter().map(|h| h.norm()).collect())
        .collect()
}

/// Local maxima (f, value) of a sampled curve inside [lo, hi], largest first.
pub fn peaks(freqs: &[f64], y: &[f64], lo: f64, hi: f64) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = (1..freqs.len().saturating_sub(1))
        .filter(|&i| freqs[i] >= lo && freqs[i] <= hi && y[i] > y[i - 1] && y[i] >= y[i + 1])
        .map(|i| (freqs[i], y[i]))
        .collect();
    p.sort_by(|a, b| b.1.total_cmp(&a.1));
    p
}

/// The points of [`STANDARD_POINTS`] by name, in order.
pub const POINT_NAMES: [&str; 3] = ["centre", "bogie1", "bogie2"];

// ---------------------------------------------------------------------------------------------
// Validation against seed 002's measurements (002 §4)
// ---------------------------------------------------------------------------------------------

/// Length of the records 002 transforms (a 2-minute sequence, 002 §3): its FFT lines are
/// Δf = 1/120 Hz apart.
pub const SEED002_RECORD_S: f64 = 120.0;

/// The running speed of 002's validation records, km/h (002 §4).
pub const SEED002_SPEED_KMH: f64 = 6.0;

/// One resonance peak that 002 §4 reads off its measured rms acceleration spectra.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuredPeak {
    /// Where: [`CarbodyPoint::Centre`] or above the front bogie ([`CarbodyPoint::Bogie1`]).
    pub point: CarbodyPoint,
    /// Short name of the point, as in [`POINT_NAMES`].
    pub point_name: &'static str,
    /// 002's wording of the mode.
    pub description: &'static str,
    /// The mode in this crate's labels ([`crate::linear::modes::Mode::label`]).
    pub label: &'static str,
    /// Its symmetry tag ("symmetric" / "antisymmetric"; "" = either).
    pub symmetry: &'static str,
    /// Measured peak frequency, Hz.
    pub f_hz: f64,
    /// Measured rms acceleration at the peak, m/s², where 002 gives it.
    pub a_rms: Option<f64>,
}

/// 002 §4: the peaks of the measured rms acceleration spectra at 6 km/h, at the carbody centre
/// and above the front bogie. 002 calls the 9.3 Hz peak above the bogie "the high frequency of
/// the pitch movement", one of the antisymmetric motions; this model's two bogie-pitch modes
/// lie 0.01 Hz apart and the symmetric motions dominate above bogie 1 at 8–12 Hz, so that row
/// takes either symmetry (tag ""). The ≈ 9 Hz peak at the centre, which only symmetric motions
/// reach, is the symmetric bogie pitch.
pub const SEED002_MEASURED: [MeasuredPeak; 7] = [
    MeasuredPeak {
        point: CarbodyPoint::Centre,
        point_name: "centre",
        description: "bounce",
        label: "carbody bounce",
        symmetry: "symmetric",
        f_hz: 1.17,
        a_rms: Some(0.9e-2),
    },
    MeasuredPeak {
        point: CarbodyPoint::Centre,
        point_name: "centre",
        description: "symmetric bending",
        label: "carbody symmetric bending",
        symmetry: "symmetric",
        f_hz: 8.2,
        a_rms: Some(0.4e-2),
    },
    MeasuredPeak {
        point: CarbodyPoint::Centre,
        point_name: "centre",
        description: "bogie pitch",
        label: "bogie pitch",
        symmetry: "symmetric",
        f_hz: 9.0,
        a_rms: None,
    },
    MeasuredPeak {
        point: CarbodyPoint::Bogie1,
        point_name: "bogie1",
        description: "bounce",
        label: "carbody bounce",
        symmetry: "symmetric",
        f_hz: 1.17,
        a_rms: Some(1.2e-2),
    },
    MeasuredPeak {
        point: CarbodyPoint::Bogie1,
        point_name: "bogie1",
        description: "pitch (low)",
        label: "carbody pitch",
        symmetry: "antisymmetric",
        f_hz: 1.8,
        a_rms: Some(0.6e-2),
    },
    MeasuredPeak {
        point: CarbodyPoint::Bogie1,
        point_name: "bogie1",
        description: "symmetric bending",
        label: "carbody symmetric bending",
        symmetry: "symmetric",
        f_hz: 8.2,
        a_rms: Some(0.3e-2),
    },
    MeasuredPeak {
        point: CarbodyPoint::Bogie1,
        point_name: "bogie1",
        description: "pitch (high), bogie",
        label: "bogie pitch",
        symmetry: "",
        f_hz: 9.3,
        a_rms: None,
    },
];

/// |H_a|² of the carbody acceleration at one point, ((m/s²)/m)², on a frequency grid, split the
/// ways the validation needs (see [`bogie_averaged_transfer`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PointTransfer {
    /// The point.
    pub point: CarbodyPoint,
    /// One profile under all four wheelsets with their delays (the plain [`RandomResponse`]).
    pub coherent: Vec<f64>,
    /// Averaged over the phase between the two bogies' excitations: |H_A|² + |H_B|².
    pub averaged: Vec<f64>,
    /// The part of `averaged` carried by the symmetric motions: |H_A⁺|² + |H_B⁺|².
    pub symmetric: Vec<f64>,
    /// The part carried by the antisymmetric motions: |H_A⁻|² + |H_B⁻|².
    pub antisymmetric: Vec<f64>,
}

impl PointTransfer {
    /// Share of the symmetric motions at grid index i: sym/(sym + antisym), in [0, 1].
    pub fn symmetric_share(&self, i: usize) -> f64 {
        let (s, a) = (self.symmetric[i], self.antisymmetric[i]);
        if s + a > 0.0 {
            s / (s + a)
        } else {
            0.5
        }
    }
}

/// The carbody acceleration transfer at `points` for one track profile passed at `speed_kmh`,
/// with the response to the two bogies' wheelsets kept apart.
///
/// Let H_A (H_B) be the acceleration per unit irregularity due to the wheelsets of bogie 1
/// (bogie 2) alone, each with its own delay. The plain spectrum is |H_A + H_B|²·G_η; its
/// cross term 2Re(H_A·H_B*) oscillates with the phase ω·2a_c/V, i.e. with period V/(2a_c) in
/// frequency (0.088 Hz at 6 km/h: a local maximum every ten FFT lines of a 2-minute record).
/// Averaged over that phase it vanishes: `averaged` = |H_A|² + |H_B|², which keeps the
/// resonances and the bogie-wheelbase filter (period V/(2a_b), 0.65 Hz at 6 km/h) but not the
/// carbody-wheelbase comb. It is the spectrum of a ride whose two bogies see uncorrelated
/// profiles of the same PSD, and the limit of averaging the plain spectrum over a small speed
/// spread (±1 km/h at 6 km/h moves the comb by more than two periods at 1 Hz).
///
/// `symmetric` / `antisymmetric` project every coordinate response onto the mirror-symmetric
/// and antisymmetric motions ([`Model::mirror`], q± = (q ± Pq)/2) before forming the same sums.
/// Fails for a model without mirror symmetry.
pub fn bogie_averaged_transfer(
    model: &Model,
    speed_kmh: f64,
    freqs_hz: &[f64],
    points: &[CarbodyPoint],
) -> Result<Vec<PointTransfer>> {
    use crate::model::N_INPUTS;
    use num_complex::Complex64;
    let speed = speed_kmh / 3.6;
    super::spectrum::check_speed(speed)?;
    let mirror = model.mirror().ok_or_else(|| {
        RideError::InvalidInput(
            "the model has no mirror symmetry (equipment off the centre)".into(),
        )
    })?;
    let frf = Frf::new(model);
    let s = model.params.wheelset_positions();
    let rows: Vec<Vec<f64>> = points.iter().map(|p| model.carbody_row(*p)).collect();
    let mut out: Vec<PointTransfer> = points
        .iter()
        .map(|&point| PointTransfer {
            point,
            coherent: Vec::with_capacity(freqs_hz.len()),
            averaged: Vec::with_capacity(freqs_hz.len()),
            symmetric: Vec::with_capacity(freqs_hz.len()),
            antisymmetric: Vec::with_capacity(freqs_hz.len()),
        })
        .collect();
    let zero = Complex64::new(0.0, 0.0);
    for &f in freqs_hz {
        let w = 2.0 * std::f64::consts::PI * f;
        let u: [Complex64; N_INPUTS] = s.map(|sj| Complex64::from_polar(1.0, w * sj / speed));
        let mut parts = Vec::with_capacity(2);
        for bogie in 0..2 {
            let mut ub = [zero; N_INPUTS];
            ub[2 * bogie] = u[2 * bogie];
            ub[2 * bogie + 1] = u[2 * bogie + 1];
            let q = frf.coordinates(f, Excitation::Custom(ub)).ok_or_else(|| {
                RideError::InvalidInput(format!("singular dynamic stiffness at {f} Hz"))
            })?;
            let mut pq = vec![zero; q.len()];
            for (i, &(j, sign)) in mirror.iter().enumerate() {
                pq[j] = q[i] * sign;
            }
            let acc: Vec<(Complex64, Complex64)> = rows
                .iter()
                .map(|r| {
                    let (mut full, mut sym) = (zero, zero);
                    for (k, rk) in r.iter().enumerate() {
                        full += q[k] * *rk;
                        sym += (q[k] + pq[k]) * (0.5 * *rk);
                    }
                    (-w * w * full, -w * w * sym)
                })
                .collect();
            parts.push(acc);
        }
        for (p, o) in out.iter_mut().enumerate() {
            let ((a, a_s), (b, b_s)) = (parts[0][p], parts[1][p]);
            o.coherent.push((a + b).norm_sqr());
            o.averaged.push(a.norm_sqr() + b.norm_sqr());
            o.symmetric.push(a_s.norm_sqr() + b_s.norm_sqr());
            o.antisymmetric
                .push((a - a_s).norm_sqr() + (b - b_s).norm_sqr());
        }
    }
    Ok(out)
}

/// The FFT-line grid f_k = k/T of a record of length `record_s` inside [lo, hi] Hz.
pub fn fft_line_grid(record_s: f64, lo_hz: f64, hi_hz: f64) -> Vec<f64> {
    let k0 = (lo_hz * record_s).ceil() as i64;
    let k1 = (hi_hz * record_s).floor() as i64;
    (k0..=k1).map(|k| k as f64 / record_s).collect()
}

/// rms amplitude of one FFT line, a_rms(f_k) = √(G(f_k)·Δf), for a one-sided PSD G in
/// units²/Hz: the mean square the line carries in a record of length 1/Δf. (A "peak" amplitude
/// spectrum would show √2 times this.)
pub fn line_rms(psd_one_sided: f64, df_hz: f64) -> f64 {
    (psd_one_sided * df_hz).sqrt()
}

/// A local maximum of a spectrum sampled on a uniform grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumPeak {
    /// Grid index of the largest sample.
    pub index: usize,
    /// Frequency, Hz, refined by a parabola through ln y at the three samples around the maximum.
    pub f_hz: f64,
    /// The value at the largest sample.
    pub value: f64,
}

/// Local maxima of y on a uniform grid inside [lo, hi], in increasing frequency.
pub fn refined_peaks(freqs: &[f64], y: &[f64], lo: f64, hi: f64) -> Vec<SpectrumPeak> {
    let n = freqs.len().min(y.len());
    (1..n.saturating_sub(1))
        .filter(|&i| freqs[i] >= lo && freqs[i] <= hi && y[i] > y[i - 1] && y[i] >= y[i + 1])
        .filter(|&i| y[i - 1] > 0.0 && y[i + 1] > 0.0)
        .map(|i| {
            let (l0, l1, l2) = (y[i - 1].ln(), y[i].ln(), y[i + 1].ln());
            let d = l0 - 2.0 * l1 + l2;
            let h = 0.5 * (freqs[i + 1] - freqs[i - 1]);
            let delta = if d < 0.0 {
                (0.5 * (l0 - l2) / d).clamp(-0.5, 0.5)
            } else {
                0.0
            };
            SpectrumPeak {
                index: i,
                f_hz: freqs[i] + delta * h,
                value: y[i],
            }
        })
        .collect()
}

/// A peak of the modelled (bogie-averaged) spectrum at one point, attributed to a mode.
#[derive(Debug, Clone, PartialEq)]
pub struct AttributedPeak {
    /// The peak (value: the acceleration PSD, (m/s²)²/Hz, of the first track spectrum).
    pub peak: SpectrumPeak,
    /// Share of the symmetric motions there.
    pub symmetric_share: f64,
    /// "symmetric" where that share is ≥ 0.5, else "antisymmetric".
    pub symmetry: &'static str,
    /// The nearest damped mode of that symmetry (label, damped frequency Hz), if any.
    pub mode: Option<(String, f64)>,
    /// d ln f_peak / d ln V from the spectra at V(1 ± 2 %): ≈ 0 for a resonance, ≈ 1 for a
    /// lobe of the geometric (wheelbase) filter, whose extrema sit at multiples of V/(4a_b).
    pub speed_exponent: f64,
}

/// Modes that can show in the carbody's 0.5–12 Hz spectrum: everything except the contact
/// and rail modes (> 40 Hz).
fn vehicle_modes(modes: &[crate::linear::modes::Mode]) -> Vec<&crate::linear::modes::Mode> {
    modes
        .iter()
        .filter(|m| m.frequency_hz < 40.0 && !m.symmetry.is_empty())
        .collect()
}

/// One line of the comparison with 002's measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidationRow {
    /// The measured peak (002 §4).
    pub measured: MeasuredPeak,
    /// Damped eigenfrequency |λ|/2π of the mode with that label and symmetry, Hz.
    pub f_eigen_hz: Option<f64>,
    /// Its damping ratio.
    pub damping_ratio: Option<f64>,
    /// Undamped eigenfrequency of that mode, Hz.
    pub f_undamped_hz: Option<f64>,
    /// The modelled peak: among the local maxima of the bogie-averaged spectrum attributed to
    /// this mode ([`AttributedPeak::mode`], with the row's symmetry), the one nearest to the
    /// damped eigenfrequency.
    pub peak: Option<AttributedPeak>,
    /// Modelled rms per FFT line at that peak, m/s², one per track spectrum.
    pub a_model: Vec<f64>,
    /// Largest rms line of the plain (coherent, unaveraged) spectrum within half a
    /// carbody-wheelbase period V/(4a_c) of the peak, m/s², one per track spectrum.
    pub a_model_coherent_max: Vec<f64>,
}

/// One modelled spectrum (for one track spectrum) at the validation points.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidationSpectrum {
    /// Spectrum name.
    pub name: String,
    /// One-sided track PSD on the grid, m²/Hz.
    pub track_psd: Vec<f64>,
    /// Per point: bogie-averaged acceleration PSD, (m/s²)²/Hz.
    pub averaged_psd: Vec<Vec<f64>>,
    /// Per point: plain (coherent) acceleration PSD, (m/s²)²/Hz.
    pub coherent_psd: Vec<Vec<f64>>,
}

/// The model's side of 002's validation (see the `validation002` section of docs/ride.md).
#[derive(Debug, Clone, PartialEq)]
pub struct Validation002 {
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// FFT line spacing, Hz (1/record length).
    pub df_hz: f64,
    /// The FFT-line grid, Hz.
    pub freqs_hz: Vec<f64>,
    /// Points (centre, bogie 1).
    pub points: Vec<CarbodyPoint>,
    /// The transfer functions at each point.
    pub transfer: Vec<PointTransfer>,
    /// One entry per track spectrum.
    pub spectra: Vec<ValidationSpectrum>,
    /// The model's damped modes.
    pub modes: Vec<crate::linear::modes::Mode>,
    /// The model's undamped modes.
    pub undamped: Vec<crate::linear::modes::Mode>,
    /// Every peak of the bogie-averaged acceleration PSD (first spectrum) in the band, per point;
    /// `peak.value` is that PSD, (m/s²)²/Hz.
    pub peaks: Vec<Vec<AttributedPeak>>,
    /// The comparison, in the order of [`SEED002_MEASURED`].
    pub rows: Vec<ValidationRow>,
}

/// Runs the model's side of 002's validation: `model` at `speed_kmh` on each of `spectra`,
/// spectra on the FFT lines of a `record_s`-second record inside [lo, hi] Hz, at the centre
/// and above bogie 1; peaks attributed to modes; the rows of [`SEED002_MEASURED`] matched.
pub fn validation002(
    model: &Model,
    spectra: &[(String, TrackSpectrum)],
    speed_kmh: f64,
    record_s: f64,
    band_hz: (f64, f64),
) -> Result<Validation002> {
    use crate::linear::{modes, SecondOrder};
    if !(record_s.is_finite() && record_s > 0.0) {
        return Err(RideError::InvalidInput(format!(
            "record length must be positive, got {record_s} s"
        )));
    }
    let df = 1.0 / record_s;
    let freqs = fft_line_grid(record_s, band_hz.0, band_hz.1);
    if freqs.len() < 3 {
        return Err(RideError::InvalidBand(format!(
            "fewer than three FFT lines in [{}, {}] Hz",
            band_hz.0, band_hz.1
        )));
    }
    let points = vec![CarbodyPoint::Centre, CarbodyPoint::Bogie1];
    let transfer = bogie_averaged_transfer(model, speed_kmh, &freqs, &points)?;
    let sys = SecondOrder::assemble(model);
    let damped = modes::damped_modes(model, &sys);
    let undamped = modes::undamped_modes(model, &sys);
    let candidates = vehicle_modes(&damped);
    let (_, first) = spectra
        .first()
        .ok_or_else(|| RideError::InvalidInput("at least one track spectrum is needed".into()))?;
    let track_psd = |s: &TrackSpectrum, kmh: f64| -> Result<Vec<f64>> {
        s.validate()?;
        freqs
            .iter()
            .map(|&f| s.psd_temporal_one_sided_hz(f, kmh / 3.6))
            .collect()
    };
    let times =
        |h: &[f64], g: &[f64]| -> Vec<f64> { h.iter().zip(g).map(|(h, g)| h * g).collect() };
    let mut out_spectra = Vec::new();
    for (name, s) in spectra {
        let g = track_psd(s, speed_kmh)?;
        out_spectra.push(ValidationSpectrum {
            name: name.clone(),
            averaged_psd: transfer.iter().map(|t| times(&t.averaged, &g)).collect(),
            coherent_psd: transfer.iter().map(|t| times(&t.coherent, &g)).collect(),
            track_psd: g,
        });
    }
    // Peaks of the acceleration PSD on the first spectrum (the ORE B176 levels differ only by
    // a factor, so they share their peaks), and of the same at V(1 ± 2 %) for the speed
    // exponent of each peak.
    let dv = 0.02;
    let (v_slow, v_fast) = (speed_kmh * (1.0 - dv), speed_kmh * (1.0 + dv));
    let slow = bogie_averaged_transfer(model, v_slow, &freqs, &points)?;
    let fast = bogie_averaged_transfer(model, v_fast, &freqs, &points)?;
    let (g_slow, g_fast) = (track_psd(first, v_slow)?, track_psd(first, v_fast)?);
    let (lo, hi) = band_hz;
    let nearest = |list: &[SpectrumPeak], f: f64| -> Option<f64> {
        list.iter()
            .min_by(|a, b| (a.f_hz - f).abs().total_cmp(&(b.f_hz - f).abs()))
            .map(|p| p.f_hz)
    };
    let mut peaks = Vec::new();
    for (p, t) in transfer.iter().enumerate() {
        let ps = refined_peaks(&freqs, &times(&slow[p].averaged, &g_slow), lo, hi);
        let pf = refined_peaks(&freqs, &times(&fast[p].averaged, &g_fast), lo, hi);
        let list: Vec<AttributedPeak> =
            refined_peaks(&freqs, &out_spectra[0].averaged_psd[p], lo, hi)
                .into_iter()
                .map(|pk| {
                    let share = t.symmetric_share(pk.index);
                    let symmetry = if share >= 0.5 {
                        "symmetric"
                    } else {
                        "antisymmetric"
                    };
                    let mode = candidates
                        .iter()
                        .filter(|m| m.symmetry == symmetry)
                        .min_by(|a, b| {
                            (a.frequency_hz - pk.f_hz)
                                .abs()
                                .total_cmp(&(b.frequency_hz - pk.f_hz).abs())
                        })
                        .map(|m| (m.label.clone(), m.frequency_hz));
                    let speed_exponent = match (nearest(&ps, pk.f_hz), nearest(&pf, pk.f_hz)) {
                        (Some(a), Some(b)) => (b / a).ln() / (v_fast / v_slow).ln(),
                        _ => f64::NAN,
                    };
                    AttributedPeak {
                        peak: pk,
                        symmetric_share: share,
                        symmetry,
                        mode,
                        speed_exponent,
                    }
                })
                .collect();
        peaks.push(list);
    }
    let speed = speed_kmh / 3.6;
    let half_comb = speed / (4.0 * model.params.a_c);
    let rows = SEED002_MEASURED
        .iter()
        .map(|m| {
            let p = points.iter().position(|x| *x == m.point).unwrap_or(0);
            let fits = |label: &str, symmetry: &str| {
                label == m.label && (m.symmetry.is_empty() || symmetry == m.symmetry)
            };
            let mode = damped.iter().find(|x| fits(&x.label, &x.symmetry));
            let und = undamped.iter().find(|x| fits(&x.label, &x.symmetry));
            let f_eigen = mode.map(|x| x.frequency_hz);
            let peak = f_eigen.and_then(|fe| {
                peaks[p]
                    .iter()
                    .filter(|a| a.mode.as_ref().is_some_and(|(l, _)| fits(l, a.symmetry)))
                    .min_by(|a, b| {
                        (a.peak.f_hz - fe)
                            .abs()
                            .total_cmp(&(b.peak.f_hz - fe).abs())
                    })
                    .cloned()
            });
            let (a_model, a_coh) = match &peak {
                Some(pk) => {
                    let f0 = pk.peak.f_hz;
                    let a: Vec<f64> = out_spectra
                        .iter()
                        .map(|s| line_rms(s.averaged_psd[p][pk.peak.index], df))
                        .collect();
                    let c: Vec<f64> = out_spectra
                        .iter()
                        .map(|s| {
                            freqs
                                .iter()
                                .zip(&s.coherent_psd[p])
                                .filter(|(f, _)| (**f - f0).abs() <= half_comb)
                                .map(|(_, g)| line_rms(*g, df))
                                .fold(0.0, f64::max)
                        })
                        .collect();
                    (a, c)
                }
                None => (Vec::new(), Vec::new()),
            };
            ValidationRow {
                measured: *m,
                f_eigen_hz: f_eigen,
                damping_ratio: mode.map(|x| x.damping_ratio),
                f_undamped_hz: und.map(|x| x.frequency_hz),
                peak,
                a_model,
                a_model_coherent_max: a_coh,
            }
        })
        .collect();
    Ok(Validation002 {
        speed_kmh,
        df_hz: df,
        freqs_hz: freqs,
        points,
        transfer,
        spectra: out_spectra,
        modes: damped,
        undamped,
        peaks,
        rows,
    })
}

/// The carbody pitch frequency (damped, Hz) of a few variants of a vehicle, to show what sets
/// it: the extended model as given, without / with a ten times stiffer secondary longitudinal
/// link, the 7-DOF rigid-track model (bogie longitudinally fixed) with the link as given,
/// removed and stiffened to 30 MN/m, and the extended model with J_c halved (the thesis's
/// J = ½·m·i²).
pub fn carbody_pitch_variants(params: &Params) -> Result<Vec<(String, f64)>> {
    use crate::linear::{modes, SecondOrder};
    let pitch = |p: &Params, t: TrackModel| -> Result<f64> {
        let m = build_model(p, t)?;
        let sys = SecondOrder::assemble(&m);
        modes::damped_modes(&m, &sys)
            .into_iter()
            .find(|x| x.label == "carbody pitch")
            .map(|x| x.frequency_hz)
            .ok_or_else(|| RideError::InvalidInput("no carbody pitch mode found".into()))
    };
    let with = |f: &dyn Fn(&mut Params)| {
        let mut q = params.clone();
        f(&mut q);
        q
    };
    let kxc = params.k_xc;
    let ext = TrackModel::ExtendedElastic;
    let rig = TrackModel::Rigid;
    Ok(vec![
        (
            format!("22 DOF, k_xc = {:.0} MN/m", kxc / 1e6),
            pitch(params, ext)?,
        ),
        (
            "22 DOF, k_xc = 0".into(),
            pitch(&with(&|q| q.k_xc = 0.0), ext)?,
        ),
        (
            format!("22 DOF, k_xc = {:.0} MN/m", 10.0 * kxc / 1e6),
            pitch(&with(&|q| q.k_xc = 10.0 * kxc), ext)?,
        ),
        (
            format!("7 DOF rigid track, k_xc = {:.0} MN/m", kxc / 1e6),
            pitch(params, rig)?,
        ),
        (
            "7 DOF rigid track, k_xc = 0".into(),
            pitch(&with(&|q| q.k_xc = 0.0), rig)?,
        ),
        (
            "7 DOF rigid track, k_xc = 30 MN/m".into(),
            pitch(&with(&|q| q.k_xc = 30e6), rig)?,
        ),
        (
            "22 DOF, J_c halved (J = ½·m·i²)".into(),
            pitch(&with(&|q| q.J_c *= 0.5), ext)?,
        ),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::preset;

    #[test]
    fn damping_ratio_definitions() {
        let t = preset("thesis").unwrap();
        // 004 §5: ζ_s = 68.88 kN·s/m / (2·√(2.4 MN/m · 34 320 kg)) = 0.12
        assert!((secondary_damping_ratio(&t) - 0.12).abs() < 1e-4);
        let mut p = t.clone();
        set_secondary_damping_ratio(&mut p, 0.3);
        assert!((secondary_damping_ratio(&p) - 0.3).abs() < 1e-12);
        let e = preset("seed003").unwrap();
        let mut q = e.clone();
        set_equipment_damping_ratio(&mut q, 0.025);
        assert!((equipment_damping_ratio(&q) - 0.025).abs() < 1e-12);
        // 003 eq 30 written with the totals: 4c/(2√(4k·m)), 4c = 2·c_ze, 4k = 2·k_ze
        let z = 2.0 * q.c_ze / (2.0 * (2.0 * q.k_ze * q.m_e).sqrt());
        assert!((z - 0.025).abs() < 1e-12);
    }

    #[test]
    fn falling_intervals_and_minimum() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let y = [1.0, 2.0, 3.0, 2.0, 1.5, 2.5, 4.0];
        let f = falling_intervals(&x, &y, 0.1);
        assert_eq!(f.len(), 1);
        assert_eq!((f[0].from, f[0].to), (2.0, 4.0));
        assert!((f[0].drop() - 0.5).abs() < 1e-12);
        let xs: Vec<f64> = (0..11).map(|i| i as f64 * 0.1).collect();
        let ys: Vec<f64> = xs.iter().map(|x| (x - 0.37f64).powi(2) + 1.0).collect();
        let m = minimum(&xs, &ys);
        assert!(m.interior && (m.x - 0.37).abs() < 1e-9 && (m.y - 1.0).abs() < 1e-9);
        let m = minimum(&xs, &xs);
        assert!(!m.interior && m.x == 0.0);
    }

    #[test]
    fn interpolation_is_exact_on_a_line() {
        let x = [0.0, 0.1, 0.3, 0.6];
        let y: Vec<f64> = x.iter().map(|v| 2.0 - 3.0 * v).collect();
        assert!((interpolate(&x, &y, 0.2) - 1.4).abs() < 1e-15);
        assert!((interpolate(&x, &y, 0.6) - 0.2).abs() < 1e-15);
        assert!(interpolate(&x, &y, 0.7).is_nan());
    }
}
