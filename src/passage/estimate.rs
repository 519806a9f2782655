//! Step doubling: the error of a figure computed with a step h, estimated from the same
//! figure computed with 2h (Richardson). With a scheme of order p, F(h) = F + c·hᵖ + …, so
//! F(h) − F(2h) = −(2ᵖ − 1)·c·hᵖ and the error of F(h) is about |F(h) − F(2h)|/(2ᵖ − 1).
//! The co-simulation's coupling is second order (p = 2: a third of the difference).

use super::{rel_diff, PassageFigures};

/// The coupling order p of the co-simulation's default schemes (linear extrapolation, and
/// the error of the figures of the default passage halving as h² does).
pub const COUPLING_ORDER: i32 = 2;

/// The estimated relative error of a figure `fine` = F(h) of a scheme of order `order`, from
/// `coarse` = F(2h): |F(h) − F(2h)| / |F(2h)| / (2ᵖ − 1) (absolute if F(2h) = 0).
pub fn step_doubling(fine: f64, coarse: f64, order: i32) -> f64 {
    rel_diff(fine, coarse) / (2f64.powi(order) - 1.0)
}

/// The step-doubling estimate of every figure of `fine` (computed with h) from `coarse`
/// (2h), at [`COUPLING_ORDER`], keyed as [`PassageFigures::named`].
pub fn figure_estimates(
    fine: &PassageFigures,
    coarse: &PassageFigures,
) -> Vec<(&'static str, f64)> {
    fine.named()
        .iter()
        .zip(coarse.named())
        .map(|(f, c)| (f.key, step_doubling(f.value, c.value, COUPLING_ORDER)))
        .collect()
}

/// The largest of [`figure_estimates`], and the figure it is of.
pub fn worst_estimate(
    fine: &PassageFigures,
    coarse: &PassageFigures,
) -> Option<(&'static str, f64)> {
    figure_estimates(fine, coarse)
        .into_iter()
        .max_by(|x, y| x.1.total_cmp(&y.1))
}

/// A passage computed with a step whose step-doubling estimate is below a target.
#[derive(Debug, Clone)]
pub struct Converged<T> {
    /// The step used, s.
    pub step: f64,
    /// Its figures.
    pub figures: PassageFigures,
    /// The figure with the largest estimate, and that estimate (relative).
    pub estimate: (&'static str, f64),
    /// What the computation returned besides the figures at that step (e.g. its record).
    pub record: T,
}

/// Halves the step from `h` (at most three times, to h/8) until the step-doubling estimate
/// of every figure is at most `target` (relative): `figures_at(step)` computes the passage
/// with `step`, returning its figures and its record. The run at 2h comes first; the fine
/// run of one try is the coarse run of the next, so k halvings cost k + 2 runs.
pub fn halve_until_converged<T, E>(
    h: f64,
    target: f64,
    mut figures_at: impl FnMut(f64) -> Result<(PassageFigures, T), E>,
) -> Result<Converged<T>, E> {
    let mut step = h;
    let mut coarse = figures_at(2.0 * h)?.0;
    loop {
        let (figures, record) = figures_at(step)?;
        let estimate = worst_estimate(&figures, &coarse).unwrap_or(("", 0.0));
        if estimate.1 <= target || step < h / 7.0 {
            return Ok(Converged {
                step,
                figures,
                estimate,
                record,
            });
        }
        coarse = figures;
        step /= 2.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::passage::WorstCoach;

    /// Figures whose every value is `v`.
    fn all(v: f64) -> PassageFigures {
        PassageFigures {
            z_down: v,
            theta: v,
            deck_acc: v,
            deck_acc_en: v,
            carbody: [(v, v); 3],
            min_load: v,
            max_load: v,
            contact_lost: false,
            coach: WorstCoach::default(),
        }
    }

    #[test]
    fn richardson_recovers_the_leading_error_term() {
        // First order: F(h) = 1 + 0.3 h, the error of F(h) is 0.3 h exactly.
        let f = |h: f64| 1.0 + 0.3 * h;
        let h = 0.01;
        let est = step_doubling(f(h), f(2.0 * h), 1);
        assert!((est - 0.3 * h / f(2.0 * h)).abs() < 1e-15, "{est}");
        // Second order: F(h) = 2 − 5 h², error 5 h² relative to F(2h).
        let g = |h: f64| 2.0 - 5.0 * h * h;
        let est = step_doubling(g(h), g(2.0 * h), 2);
        assert!((est - 5.0 * h * h / g(2.0 * h)).abs() < 1e-15, "{est}");
        // Applied to a first-order signal, the second-order formula is low by a factor 3.
        let est2 = step_doubling(f(h), f(2.0 * h), 2);
        assert!((3.0 * est2 - 0.3 * h / f(2.0 * h)).abs() < 1e-15);
    }

    #[test]
    fn halving_stops_at_the_target() {
        // F(h) = 1 + c·h² with c = 1e4: at h = 1e-3 the estimate is ≈ c·h² = 1 %, at h/2
        // 0.25 %: one halving to meet 0.5 %.
        let mut calls = Vec::new();
        let c = 1e4;
        let r = halve_until_converged(1e-3, 5e-3, |h| {
            calls.push(h);
            Ok::<_, ()>((all(1.0 + c * h * h), h))
        })
        .unwrap();
        assert_eq!(calls, vec![2e-3, 1e-3, 5e-4]);
        assert_eq!(r.step, 5e-4);
        assert_eq!(r.record, 5e-4);
        let exact = c * 5e-4 * 5e-4 / (1.0 + c * 1e-6);
        assert!((r.estimate.1 - exact).abs() < 1e-12, "{:?}", r.estimate);
        // Every figure has the same estimate: `max_by` names the last of them.
        assert_eq!(r.estimate.0, "max_wheel_load");
        // Never below h/8.
        let r = halve_until_converged(1e-3, 0.0, |h| Ok::<_, ()>((all(1.0 + h), ()))).unwrap();
        assert_eq!(r.step, 1.25e-4);
    }
}
