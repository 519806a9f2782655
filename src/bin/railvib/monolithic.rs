//! `railvib cosim --monolithic`: the train's passage by the library's monolithic model
//! ([`railvib::passage::report::TrainSummary`]), on the track layer with `--track`, printed,
//! plotted and written as a co-simulated passage is.

use crate::common::{emit, emit_json, write_passage_csv};
use crate::coupled::Setup;
use crate::plot::{draw, passage_plot};
use railvib::bridge::coupled::Train;
use railvib::passage::report::{TrackPreset, TrainSummary};
use railvib::passage::SampledPassage;
use std::path::Path;

/// What `railvib cosim --monolithic` writes and how.
pub struct Outputs<'a> {
    /// `--csv`.
    pub csv: Option<&'a Path>,
    /// `--plot`.
    pub plot: Option<&'a Path>,
    /// `--plot-over position`.
    pub over_position: bool,
    /// `--json`.
    pub json: bool,
    /// `--track`.
    pub track: &'a str,
    /// `--speed-kmh`.
    pub speed_kmh: f64,
}

/// `--monolithic`: the train's passage by the monolithic model; `--csv` and `--plot` write
/// its time series as those of a co-simulated passage (on a track, the plot compares its
/// wheel loads with the bare deck's).
pub fn train_summary(a: &Outputs, s: &Setup, train: &Train) -> Result<(), String> {
    let h = s.options.step_size;
    let track = TrackPreset::from_name(a.track).map_err(|e| e.to_string())?;
    let t = TrainSummary::compute(
        &s.params,
        &s.bridge,
        train,
        a.speed_kmh,
        s.x_start,
        h,
        track,
    )
    .map_err(|e| e.to_string())?;
    let sampled = SampledPassage::of_train(&t.passage);
    let sig = sampled.signals();
    if let Some(path) = a.csv {
        write_passage_csv(path, &sig)?;
    }
    let (title, time) = (t.plot_title(), &t.passage.time);
    if let (Some(path), Some(_)) = (a.plot, &t.track) {
        // On a track, the plot compares the wheel loads with those on the bare deck.
        draw(
            &t.wheel_load_chart(&s.params, &s.bridge)
                .map_err(|e| e.to_string())?,
            path,
        )?;
    } else {
        passage_plot(
            a.plot,
            a.over_position,
            &title,
            "monolithic model",
            time,
            || Some(t.positions()),
            &sig,
            None,
        )?;
    }
    if a.json {
        return emit_json(&t.json());
    }
    let bare = if t.track.is_none() {
        crate::common::BARE_DECK
    } else {
        ""
    };
    emit(&(t.table() + bare))
}
