//! `railvib params`.

use crate::common::{emit, outln};
use railvib::params::{preset, PARAMS, PRESET_NAMES};
use serde_json::json;

/// Arguments of `railvib params`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Show the values of this preset.
    #[arg(long, default_value = "seed001")]
    preset: String,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Print a Markdown table (as in docs/model.md).
    #[arg(long)]
    markdown: bool,
}

pub fn run(a: Args) -> Result<(), String> {
    let mut o = String::new();
    let p = preset(&a.preset).map_err(|e| e.to_string())?;
    if a.json {
        let rows: Vec<_> = PARAMS
            .iter()
            .map(|i| json!({"name": i.name, "value": i.get(&p), "unit": i.unit, "symbol": i.symbol, "description": i.description, "used_by": i.used_by}))
            .collect();
        let out = json!({"preset": a.preset, "params": rows, "bending_modes": p.bending_modes, "equipment": p.equipment.name()});
        outln!(
            o,
            "{}",
            serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
        );
    } else if a.markdown {
        // Every preset side by side, as in docs/model.md.
        let sets: Vec<_> = PRESET_NAMES
            .iter()
            .map(|n| preset(n).expect("preset"))
            .collect();
        outln!(
            o,
            "| name | seed symbol | unit | {} | meaning | used by |",
            PRESET_NAMES.join(" | ")
        );
        outln!(
            o,
            "|---|---|---|{}---|---|",
            "---:|".repeat(PRESET_NAMES.len())
        );
        for i in PARAMS {
            let vals: Vec<String> = sets.iter().map(|p| format!("{}", i.get(p))).collect();
            outln!(
                o,
                "| `{}` | {} | {} | {} | {} | {} |",
                i.name,
                i.symbol,
                i.unit,
                vals.join(" | "),
                i.description,
                i.used_by
            );
        }
        let bm: Vec<String> = sets.iter().map(|p| p.bending_modes.to_string()).collect();
        outln!(o, "| `bending_modes` | – | – | {} | carbody bending modes kept in the 7/15-DOF models (1: T_2; 2: T_2, T_3); the extended models always keep 2 | rigid, elastic |", bm.join(" | "));
        let eq: Vec<String> = sets
            .iter()
            .map(|p| p.equipment.name().to_string())
            .collect();
        outln!(
            o,
            "| `equipment` | – | – | {} | suspended equipment: none, rigid, elastic | all |",
            eq.join(" | ")
        );
    } else {
        outln!(
            o,
            "{:<14} {:<12} {:<10} {:>14}  meaning",
            "name",
            "symbol",
            "unit",
            a.preset
        );
        for i in PARAMS {
            outln!(
                o,
                "{:<14} {:<12} {:<10} {:>14}  {}",
                i.name,
                i.symbol,
                i.unit,
                i.get(&p),
                i.description
            );
        }
        outln!(
            o,
            "{:<14} {:<12} {:<10} {:>14}  carbody bending modes kept",
            "bending_modes",
            "-",
            "-",
            p.bending_modes
        );
        outln!(
            o,
            "{:<14} {:<12} {:<10} {:>14}  suspended equipment",
            "equipment",
            "-",
            "-",
            p.equipment.name()
        );
    }
    emit(&o)
}
