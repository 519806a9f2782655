//! The plot data of a passage and of a speed sweep: named lines on titled panels with axis
//! labels, in display units (mm, km/h), for any plotting back end to draw.

use super::{EnChecks, PassageSignals, SweepRow};
use crate::bridge::coupled::TrainPassage;

/// One line of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend entry (empty: not in the legend).
    pub name: String,
    /// Abscissae, in the panel's x unit.
    pub x: Vec<f64>,
    /// Ordinates, in the panel's y unit.
    pub y: Vec<f64>,
    /// Colour index of the back end's palette.
    pub color: usize,
    /// Dashed (a reference or a marker) rather than solid.
    pub dashed: bool,
}

impl Line {
    fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>, color: usize, dashed: bool) -> Line {
        Line {
            name: name.into(),
            x,
            y,
            color,
            dashed,
        }
    }
}

/// A panel: a title, axis labels (with units), its lines and where the legend goes.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The legend in the upper-left corner (else upper right).
    pub legend_left: bool,
    /// The lines.
    pub lines: Vec<Line>,
}

/// A figure of panels, one above the other.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Figure title.
    pub title: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// The passage's midspan deflection (mm), the leading coach's carbody accelerations and the
/// wheel load of its wheelset 1 (kN) over `x` (the times, or the leading wheelset's
/// positions: `x_label` says which), the deflection named `what` (e.g. "co-simulation"), with
/// the reference's deflection, centre acceleration and wheel load dashed where there is one.
pub fn passage_chart(
    title: &str,
    what: &str,
    x: &[f64],
    x_label: &str,
    s: &PassageSignals,
    reference: Option<&TrainPassage>,
) -> Chart {
    let mm = |y: &[f64]| y.iter().map(|v| v * 1e3).collect::<Vec<_>>();
    let mut deflection = Panel {
        title: "Bridge midspan deflection (up positive)".into(),
        x_label: x_label.into(),
        y_label: "z_midspan [mm]".into(),
        legend_left: false,
        lines: vec![Line::new(what, x.to_vec(), mm(s.z_midspan), 0, false)],
    };
    if let Some(p) = reference {
        let n = p.z_midspan.len().min(x.len());
        let y = mm(&p.z_midspan[..n]);
        deflection.lines.push(Line::new(
            "monolithic reference",
            x[..n].to_vec(),
            y,
            1,
            true,
        ));
    }
    let mut acc = Panel {
        title: "Carbody vertical acceleration".into(),
        x_label: x_label.into(),
        y_label: "acceleration [m/s²]".into(),
        legend_left: false,
        lines: Vec::new(),
    };
    let names = ["acc_centre", "acc_bogie1", "acc_bogie2"];
    for (i, (name, y)) in names.iter().zip(s.coaches[0].carbody).enumerate() {
        acc.lines
            .push(Line::new(*name, x.to_vec(), y.to_vec(), i + 2, false));
    }
    if let Some(p) = reference {
        let n = p.carbody.len().min(x.len());
        let y = p.carbody[..n].iter().map(|c| c[0][0]).collect();
        acc.lines.push(Line::new(
            "acc_centre (monolithic)",
            x[..n].to_vec(),
            y,
            1,
            true,
        ));
    }
    let kn = |y: &[f64]| y.iter().map(|v| v / 1e3).collect::<Vec<_>>();
    let mut wheels = Panel {
        title: "Wheel load of the leading wheelset".into(),
        x_label: x_label.into(),
        y_label: "wheel load [kN]".into(),
        legend_left: false,
        lines: Vec::new(),
    };
    let y = kn(s.coaches[0].wheel_load[0]);
    wheels
        .lines
        .push(Line::new("wheelset 1", x.to_vec(), y, 0, false));
    if let Some(p) = reference {
        let n = p.wheel_load.len().min(x.len());
        let y = p.wheel_load[..n].iter().map(|w| w[0] / 1e3).collect();
        wheels.lines.push(Line::new(
            "wheelset 1 (monolithic)",
            x[..n].to_vec(),
            y,
            1,
            true,
        ));
    }
    Chart {
        title: title.into(),
        panels: vec![deflection, acc, wheels],
    }
}

/// The wheel loads (kN) of the leading coach's wheelsets 1 and 4 along the passage over the
/// leading wheelset's position `x` (m from the left abutment), of `with` (the run on the
/// track) and `without` (the rail as the deck, dashed), one panel per wheelset, dashed
/// verticals where that wheelset is on an abutment (x₁ = lag and `span` + lag, `lag4` (m) the
/// distance of wheelset 4 behind wheelset 1).
pub fn wheel_load_chart(
    title: &str,
    x: &[f64],
    with: (&str, &TrainPassage),
    without: (&str, &TrainPassage),
    span: f64,
    lag4: f64,
) -> Chart {
    let panel = |j: usize| {
        let lag = if j == 0 { 0.0 } else { lag4 };
        let load = |p: &TrainPassage| -> Vec<f64> {
            p.wheel_load
                .iter()
                .take(x.len())
                .map(|w| w[j] / 1e3)
                .collect()
        };
        let (a, b) = (load(with.1), load(without.1));
        let (lo, hi) = a
            .iter()
            .chain(&b)
            .fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
        // The bare run first, so that the run on the track is drawn over it.
        let mut lines = vec![
            Line::new(without.0, x[..b.len()].to_vec(), b, 1, true),
            Line::new(with.0, x[..a.len()].to_vec(), a, 0, false),
        ];
        for xa in [lag, span + lag] {
            lines.push(Line::new("", vec![xa, xa], vec![lo, hi], 2, true));
        }
        Panel {
            title: format!(
                "Wheel load of wheelset {} (dashed: it is on an abutment)",
                j + 1
            ),
            x_label: "leading wheelset position x₁ [m]".into(),
            y_label: "wheel load [kN]".into(),
            legend_left: false,
            lines,
        }
    };
    Chart {
        title: title.into(),
        panels: vec![panel(0), panel(3)],
    }
}

/// A sweep's peak deck accelerations (EN and all modes), peak deflection against the static
/// envelope, and peak carbody acceleration over the speed (km/h), with the resonance and
/// cancellation speeds (m/s) marked by dashed verticals.
pub fn sweep_chart(
    rows: &[SweepRow],
    resonance: &[f64],
    cancellation: &[f64],
    en: &EnChecks,
    coaches: usize,
    coach_length: f64,
) -> Chart {
    let v: Vec<f64> = rows.iter().map(|r| r.speed_kmh).collect();
    let res_label = if coaches > 1 {
        "resonance f₁·d/i"
    } else {
        "resonance f₁·2a_c/i"
    };
    let axis = "speed V [km/h]";
    let marks = |mut p: Panel, top: f64| {
        for (i, x) in resonance.iter().enumerate() {
            let name = if i == 0 { res_label } else { "" };
            p.lines
                .push(Line::new(name, vec![x * 3.6; 2], vec![0.0, top], 1, true));
        }
        for (i, x) in cancellation.iter().enumerate() {
            let name = if i == 0 {
                "cancellation 2f₁L/(2i+1)"
            } else {
                ""
            };
            p.lines
                .push(Line::new(name, vec![x * 3.6; 2], vec![0.0, top], 4, true));
        }
        p
    };
    let panel = |title: String, y_label: &str, lines: Vec<Line>| Panel {
        title,
        x_label: axis.into(),
        y_label: y_label.into(),
        legend_left: true,
        lines,
    };
    let top = |y: &[f64]| 1.1 * y.iter().fold(0.0f64, |m, x| m.max(*x));
    let a_en: Vec<f64> = rows.iter().map(|r| r.fig.deck_acc_en).collect();
    let a_all: Vec<f64> = rows.iter().map(|r| r.fig.deck_acc).collect();
    let acc = marks(
        panel(
            format!(
                "Peak deck acceleration at midspan (EN 1991-2: modes 1–{})",
                en.n_en
            ),
            "acceleration [m/s²]",
            vec![
                Line::new("EN 1991-2 modes", v.clone(), a_en, 0, false),
                Line::new("all modes", v.clone(), a_all.clone(), 2, false),
            ],
        ),
        top(&a_all),
    );
    let z: Vec<f64> = rows.iter().map(|r| r.fig.z_down * 1e3).collect();
    let ends = vec![v[0], v[v.len() - 1]];
    let defl = marks(
        panel(
            "Peak midspan deflection".into(),
            "deflection [mm]",
            vec![
                Line::new("dynamic", v.clone(), z.clone(), 0, false),
                Line::new(
                    "static envelope",
                    ends,
                    vec![en.delta_stat * 1e3; 2],
                    3,
                    true,
                ),
            ],
        ),
        top(&z),
    );
    let b: Vec<f64> = rows.iter().map(|r| r.fig.peak_carbody()).collect();
    let car = marks(
        panel(
            "Peak carbody vertical acceleration (worst of centre, bogie 1, bogie 2, every coach)"
                .into(),
            "acceleration [m/s²]",
            vec![Line::new("b_v", v.clone(), b.clone(), 0, false)],
        ),
        top(&b),
    );
    let title = if coaches > 1 {
        format!("Speed sweep, {coaches} coaches of {coach_length} m (monolithic model)")
    } else {
        "Speed sweep, one coach (co-simulation)".to_string()
    };
    Chart {
        title,
        panels: vec![acc, defl, car],
    }
}
