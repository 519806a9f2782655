//! `documentation/index.html` of each FMU, generated from the same tables as its
//! modelDescription.xml (the variable table, and for RailVehicle `PARAMS`).

use railvib::fmu::description::ModelInfo;
use railvib::fmu::variable::{Causality, Type, Variable};
use railvib::fmu::{bridge, track, vehicle, VERSION};
use railvib::params::PARAMS;
use railvib::xml::{escape, real};
use std::fmt::Write;

fn start<K>(v: &Variable<K>) -> String {
    match &v.ty {
        Type::Real { start: Some(s), .. } => real(*s),
        Type::Real { start: None, .. } => "calculated".into(),
        Type::Integer { start, .. } => start.to_string(),
        Type::Boolean { start: Some(b) } => b.to_string(),
        Type::Boolean { start: None } => "calculated".into(),
        Type::String { start } => format!("\"{start}\""),
    }
}

fn unit<K>(v: &Variable<K>) -> String {
    match &v.ty {
        Type::Real {
            unit, display_unit, ..
        } => match display_unit {
            Some(d) => format!("{unit} (shown in {d})"),
            None => (*unit).to_string(),
        },
        Type::Integer { min, max, .. } => match (min, max) {
            (Some(a), Some(b)) => format!("integer {a} … {b}"),
            _ => "integer".into(),
        },
        Type::Boolean { .. } => "boolean".into(),
        Type::String { .. } => "string".into(),
    }
}

fn table<K>(out: &mut String, title: &str, rows: &[&Variable<K>], with_start: bool) {
    let _ = writeln!(out, "<h2>{}</h2>\n<table>\n<tr><th>name</th><th>value reference</th><th>unit</th>{}<th>description</th></tr>",
        escape(title), if with_start { "<th>default</th>" } else { "" });
    for v in rows {
        let _ = write!(
            out,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td>",
            escape(&v.name),
            v.vr,
            escape(&unit(v))
        );
        if with_start {
            let _ = write!(out, "<td>{}</td>", escape(&start(v)));
        }
        let _ = writeln!(
            out,
            "<td>{}</td></tr>",
            escape(&v.description.replace('@', "fmi2"))
        );
    }
    out.push_str("</table>\n");
}

/// A page: title, the model's description (`intro`, HTML), the tables of inputs, outputs and
/// parameters, then `tail` (HTML).
fn page<K>(info: &ModelInfo, title: &str, vars: &[Variable<K>], intro: &str, tail: &str) -> String {
    let pick =
        |c: Causality| -> Vec<&Variable<K>> { vars.iter().filter(|v| v.causality == c).collect() };
    let (t0, t1, h) = info.default_experiment;
    let mut out = String::with_capacity(64 * 1024);
    let _ = write!(
        out,
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{id}: {title}</title>
<style>
body {{ font-family: sans-serif; max-width: 70em; margin: 2em auto; line-height: 1.4; }}
table {{ border-collapse: collapse; margin-bottom: 1.5em; }}
td, th {{ border: 1px solid #bbb; padding: 0.2em 0.5em; vertical-align: top; text-align: left; }}
th {{ background: #eee; }}
code {{ white-space: nowrap; }}
</style>
</head>
<body>
<h1>{id} — FMI 2.0 FMU ({interfaces})</h1>
<p>Built from the <code>railvib</code> project, version {version}. GUID <code>{guid}</code>.
Default experiment: {t0} … {t1} s with communication step {h} s.</p>
"#,
        id = escape(info.model_identifier),
        interfaces = if info.model_exchange {
            "Co-Simulation and Model Exchange"
        } else {
            "Co-Simulation"
        },
        title = escape(title),
        version = escape(VERSION),
        guid = escape(info.guid),
        t0 = real(t0),
        t1 = real(t1),
        h = real(h),
    );
    out.push_str(intro);
    out.push('\n');
    table(&mut out, "Inputs", &pick(Causality::Input), true);
    table(&mut out, "Outputs", &pick(Causality::Output), false);
    table(&mut out, "Parameters", &pick(Causality::Parameter), true);
    let locals = pick(Causality::Local);
    if !locals.is_empty() {
        table(
            &mut out,
            "Model Exchange states and derivatives (locals)",
            &locals,
            false,
        );
    }
    out.push_str(tail);
    out.push_str("</body>\n</html>\n");
    out
}

/// RailVehicle's page.
pub fn vehicle_html() -> String {
    let mut tail = String::new();
    tail.push_str("<h2>Vehicle and track constants: seed symbols</h2>\n<table>\n<tr><th>parameter</th><th>seed symbol</th><th>unit</th><th>used by</th><th>meaning</th></tr>\n");
    for p in PARAMS {
        let _ = writeln!(
            tail,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(p.name),
            escape(p.symbol),
            escape(p.unit),
            escape(p.used_by),
            escape(p.description)
        );
    }
    tail.push_str("</table>\n");
    page(
        &vehicle::INFO,
        "railway vehicle–track vertical dynamics",
        &vehicle::variables::variables(),
        VEHICLE_INTRO,
        &tail,
    )
}

/// RailBridge's page.
pub fn bridge_html() -> String {
    page(
        &bridge::INFO,
        "simply supported bridge span under moving loads",
        &bridge::variables::variables(),
        BRIDGE_INTRO,
        "",
    )
}

/// RailBridgeTrack's page: RailBridge's, after a paragraph on what differs.
pub fn bridge_track_html() -> String {
    let b = bridge::Variant::Track;
    let intro = format!("{BRIDGE_TRACK_INTRO}{BRIDGE_INTRO}");
    page(
        b.info(),
        "simply supported bridge span with its ballasted track, carrying the wheelsets",
        &b.variables(),
        &intro,
        "",
    )
}

const BRIDGE_TRACK_INTRO: &str = r#"<p><b>RailBridgeTrack is RailBridge with its track layer on by default</b>: the same
library, variables and equations, with the start values <code>track_layer</code> = 2 and
<code>h_max</code> = 1e-5 s. A ballasted track (rail on pads, sleepers, ballast) lies on the deck and on
<code>approach</code> m of embankment beyond each abutment, continuous over both; it carries the
wheelsets on their Hertz contacts. Couple it with RailVehicle on the rigid track
(<code>track_model</code> = 1): the vehicle's <code>wheel_load[j]</code> → <code>force[j]</code>,
<code>x_wheelset[j]</code> → <code>x_load[j]</code>, and <code>wheel_z[j]</code>,
<code>wheel_zdot[j]</code> → the vehicle's <code>eta[j]</code>, <code>eta_rate[j]</code>, at a
communication step of 1 ms; read the wheel loads from <code>wheel_load[j]</code> here. It has no Model
Exchange interface: the layer's thousands of stiff coordinates are stepped inside the FMU. Set
<code>track_layer</code> = 0 and it is RailBridge in Co-Simulation.</p>

"#;

/// RailTrack's page.
pub fn track_html() -> String {
    page(
        &track::INFO,
        "ballasted track under moving loads",
        &track::variables::variables(),
        TRACK_INTRO,
        "",
    )
}

const TRACK_INTRO: &str = r#"<p>The plain line: a rail on discrete rail pads, sleepers, ballast masses and subgrade
(Zhai's model), under up to 64 moving axle loads, with the moving-load interface of RailBridge
(<code>force[j]</code>, <code>x_load[j]</code> → <code>rail_z[j]</code>). The rail is a finite element
beam (Timoshenko for the UIC60 preset, Euler–Bernoulli for TTB-2D's track), pinned at both ends of
a track of <code>length</code> m; x is measured from its left end.</p>

<h2>Model and assumptions</h2>
<ul>
<li><b>Presets</b> (<code>track</code>): 1 = UIC60 on concrete monoblock sleepers at 0.6 m, both rails as
one beam, with the pad, sleeper, ballast and subgrade values of Zhai, Wang, Lin (2004) and
Zhai's shear coupling of neighbouring ballast masses; 2 = the track of TTB-2D's input
<code>TrackProp_Zhai_et_al_WithBallastOnBridge</code> (no shear coupling). Every value and its source is
in the project's docs/track.md.</li>
<li><b>Support variations</b>: a stiffness transition (ballast and subgrade stiffness scaled
linearly from 1 to <code>transition_factor</code> over <code>transition_length</code> from
<code>transition_x</code>), a soft spot (subgrade stiffness × <code>soft_spot_factor</code> on
[<code>soft_spot_x</code>, <code>soft_spot_x</code> + <code>soft_spot_length</code>]) and a hanging sleeper
(no ballast under the sleeper nearest <code>hanging_sleeper_x</code>).</li>
<li><b>Stepping</b>: each communication step h is taken in ⌈h/<code>h_max</code>⌉ equal Newmark
steps (average acceleration: second order, unconditionally stable, no numerical damping); the loads
follow the inputs' Taylor polynomial over the step (<code>canInterpolateInputs</code>: the derivatives
from <code>fmi2SetRealInputDerivatives</code>, in FMI 3.0 the inputs <code>der(force)</code>,
<code>der(x_load)</code> and their second orders), or are held.</li>
<li><b>Co-Simulation only</b>: the rail elements' modes reach tens of kHz, beyond an explicit
integrator of a Model-Exchange importer; no <code>ModelExchange</code> is declared.</li>
<li><b>Outputs at a communication point</b>: <code>rail_z[j]</code> is the rail displacement (m, up)
under load j at the position reached at the end of the step; an <code>x_load[j]</code> set at the point
feeds through. <code>rail_z</code> does not depend on <code>force</code>: no algebraic loop.
Output derivatives of orders 1 and 2 (the rail's slope and curvature by central differences).</li>
<li><b>Initial state</b>: static deflection under the loads at the start time.</li>
<li><b>Ends</b>: keep the loads 20 m or more from the ends, where their reflections stay below 1e-3
of the deflection.</li>
<li><b>Coupling with RailVehicle</b> (<code>track_model = 5</code>): <code>wheel_load[j]</code> →
<code>force[j]</code>, <code>x_wheelset[j]</code> → <code>x_load[j]</code>, <code>rail_z[j]</code> → the
vehicle's <code>rail_z[j]</code>, with a communication step of 20 µs or less: the vehicle's contact
spring on the rail's local mass is a mode above 1 kHz, and exchanging the rail displacement one step
late makes it unstable at 50 µs and above (10 µs: the wheel loads within 0.4 % of the monolithic
model's dynamic peak).</li>
<li>All parameters are fixed; invalid values make <code>fmi2ExitInitializationMode</code> fail with a
message naming the parameter. FMU states can be saved, restored and serialized.</li>
</ul>
"#;

const VEHICLE_INTRO: &str = r#"<p>A four-axle passenger coach with a flexible (free–free beam) carbody and two suspension
stages, running at constant speed on rigid or lumped elastic track with vertical
irregularities, as in the seed papers of the <code>railvib</code> project.</p>

<h2>Model and assumptions</h2>
<ul>
<li><b>Linear, small motions</b> about the static equilibrium under gravity: every connection is a
linear spring–damper on a deformation Δ = a·q − b·η; M q̈ + C q̇ + K q = K<sub>u</sub> η + C<sub>u</sub> η̇.
Displacement outputs are measured from the static equilibrium; forces are dynamic (static loads excluded).</li>
<li><b>Constant speed</b> V on straight track. With the inputs <code>eta[j]</code> the importer supplies
each wheelset's irregularity (wheelset j at s<sub>j</sub> from the carbody centre sees η(V·t + s<sub>j</sub>),
i.e. trailing wheelsets lag by their distance behind over V). With <code>irregularity_source = 1</code>
an internal seeded realisation of the chosen spectrum is used and the inputs are ignored.</li>
<li><b>Exact discretisation</b>: each communication step is integrated exactly by a matrix
exponential (cached per step size); there is no internal solver, no tolerance and no
stiffness problem at any step size.</li>
<li><b>Held or linear inputs</b>: inputs are held over a step unless
<code>fmi2SetRealInputDerivatives</code> (orders 1 and 2; in FMI 3.0 the inputs
<code>der(eta)</code>, <code>der(rail_z)</code>, <code>der(eta,2)</code>, <code>der(rail_z,2)</code>)
gave their derivatives for that step (<code>canInterpolateInputs</code>); the internal generator
always supplies its exact slope.</li>
<li><b>Outputs at a communication point</b> (Co-Simulation) are computed from the state and the
input used over the last step, at its end; an input set at the point acts over the next step and
feeds through to the outputs there, as the declared <code>dependencies</code> say (the same as in
Model Exchange, where the outputs are functions of the current time, states and inputs).</li>
<li><b>Model Exchange</b>: 48 states x = [q; v] over every coordinate of any variant (the
displacement outputs and the locals <code>v_state.*</code> = q̇ − M⁻¹C<sub>u</sub>·u; absent coordinates stay 0),
so ẋ = A x + B u needs no input rate; only the rigid track's <code>contact_force[j]</code> needs
η̇, given as the input <code>eta_rate[j]</code>. Four event indicators, the wheel loads: a loss of
contact is a state event. Exact directional derivatives (A, B, C, D).</li>
<li><b>Initial state</b>: static equilibrium with the inputs at the start time (K q = K<sub>u</sub> η, q̇ = 0).</li>
<li><b>External track</b> (<code>track_model = 5</code>, 11 DOF): the wheelsets are bodies on the linear
Hertz contact whose far end is <code>eta[j] + rail_z[j]</code>; the rail displacement
<code>rail_z[j]</code> (m, up) comes from a track or bridge model (e.g. RailBridge). Give that model
<code>wheel_load[j]</code> (N, compression positive: the static load Q<sub>j0</sub> under g = 9.81 m/s² plus
<code>contact_force[j]</code>) and <code>x_wheelset[j]</code> = x_start + V·t − (s<sub>1</sub> − s<sub>j</sub>) (m).
In track models 1–4 <code>rail_z</code> must stay 0 (a non-zero value makes the next step fail).</li>
<li><b>Loss of contact</b>: <code>contact_lost[j]</code> is true while <code>wheel_load[j]</code> &lt; 0 at the end of a
step; the linear contact then carries tension and the results are not physical. The onset is logged
(<code>logStatusWarning</code>); the step itself returns OK (masters that stop on a Warning run the
passage on).</li>
<li><b>Sign conventions</b>: x runs forwards along the carbody from its rear end; bogie 1 and
wheelset 1 lead. Vertical displacements are positive upwards. Pitch angles are positive when the
front rises: a point at longitudinal offset s from a body's centre moves by z + s·θ. The carbody
deflection is w(x,t) = z<sub>c</sub> + (x − l<sub>c</sub>/2)·θ<sub>c</sub> + Σ X<sub>n</sub>(x)·T<sub>n</sub>.
Contact forces are positive in compression.</li>
<li><b>Suspension constants are the seeds' totals</b> (e.g. <code>k_zc</code> = 2k<sub>zc</sub> per bogie,
<code>k_zb</code> = 2k<sub>zb</sub> per wheelset, <code>k_H</code> = 2k<sub>H</sub> per wheelset);
inertias are J = m·i². Defaults are the seed 001 vehicle and track.</li>
<li>All parameters are fixed (FMI 2.0 has no structural parameters): set them before
<code>fmi2ExitInitializationMode</code>; invalid values make it fail with a message naming the parameter.</li>
<li>FMU states can be saved, restored and serialized (versioned, checksummed layout); a state is
restored only into an instance with the same parameters.</li>
</ul>"#;

const BRIDGE_INTRO: &str = r#"<p>A simply supported Euler–Bernoulli span (length L, bending stiffness EI, mass per
length μ) under four moving axle loads, in modal form: z(x,t) = Σ<sub>n</sub> sin(nπx/L)·q<sub>n</sub>(t),
0 ≤ x ≤ L, z positive upward, with q̈<sub>n</sub> + 2ζω<sub>n</sub>q̇<sub>n</sub> + ω<sub>n</sub>²q<sub>n</sub> =
−(2/(μL))·Σ<sub>j</sub> sin(nπx<sub>j</sub>/L)·F<sub>j</sub> and ω<sub>n</sub> = (nπ/L)²·√(EI/μ). The defaults give
f<sub>1</sub> = 3.55 Hz.</p>

<h2>Model and assumptions</h2>
<ul>
<li><b>Exact discretisation</b>: each mode's 2×2 system is advanced exactly over a communication step
(matrix exponential, cached per step size) with the modal force linear over the step — its value at
the step start plus the slope from the input derivatives of <code>force</code> and <code>x_load</code>
given by <code>fmi2SetRealInputDerivatives</code> (in FMI 3.0 the inputs <code>der(force)</code>,
<code>der(x_load)</code> and their second derivatives; <code>canInterpolateInputs</code>), or held.</li>
<li><b>Loads off the span</b> (x &lt; 0 or x &gt; L) act on nothing and see <code>rail_z</code> = 0.</li>
<li><b>Outputs at a communication point</b> (Co-Simulation) are computed from the state and the
input used over the last step, at its end; a load set at the point feeds through to them, as in
Model Exchange, where they are functions of the current states and inputs. <code>rail_z</code>
depends on <code>x_load</code> and the states, not on <code>force</code>: no algebraic loop through
the bridge.</li>
<li><b>Model Exchange</b>: 200 states, q[n] and qdot[n] of up to 100 modes (those above
<code>n_modes</code> stay 0); loads entering and leaving the span need no event (the mode shapes
vanish at the supports, so the right-hand side is continuous).</li>
<li><b>Initial state</b>: static equilibrium under the loads at the start time (undeformed when the
vehicle starts before the span).</li>
<li><b>Modal truncation</b>: with <code>n_modes</code> modes the static midspan deflection under a midspan
load is −PL³/(48EI) to about 1e-4 (10 modes).</li>
<li><b>Coupling with RailVehicle</b> (<code>track_model = 5</code>): <code>wheel_load[j]</code> →
<code>force[j]</code>, <code>x_wheelset[j]</code> → <code>x_load[j]</code>, <code>rail_z[j]</code> → the
vehicle's <code>rail_z[j]</code>.</li>
<li>All parameters are fixed; invalid values make <code>fmi2ExitInitializationMode</code> fail with a
message naming the parameter. FMU states can be saved, restored and serialized.</li>
</ul>
"#;

/// The page of an FMU's FMI 3.0 edition: the 2.0 page (same model, same table) with its title
/// changed and a section on what FMI 3.0 sees (arrays, enumerations, time, held inputs)
/// generated from the model's FMI 3.0 view.
pub fn fmi3_html(html_2: String, guid_2: &str, view: &railvib::fmi3::variables::View) -> String {
    let mut s = String::new();
    s.push_str(
        "<h2>This FMI 3.0 edition</h2>\n<p>The same model and variables as the FMI 2.0 edition \
         described below, with FMI 3.0's types: the scalars <code>name[1]</code> … \
         <code>name[n]</code> are one array <code>name</code> whose value reference is its \
         first element's (the other elements' value references are not variables here); the \
         coded parameters are enumerations, got and set with <code>fmi3GetInt64</code> / \
         <code>fmi3SetInt64</code>; <code>time</code> has value reference 0. Inputs are held \
         over a Co-Simulation step (FMI 3.0 has no input derivatives). Instantiation token \
         <code>",
    );
    s.push_str(&escape(view.extras.instantiation_token));
    s.push_str("</code>.</p>\n<table>\n<tr><th>FMI 3.0 variable</th><th>value reference</th><th>type</th><th>values</th></tr>\n");
    for v in view
        .vars
        .iter()
        .filter(|v| v.array || v.enumeration.is_some())
    {
        let values = match view.enumeration(v) {
            Some(e) => e
                .items
                .iter()
                .map(|it| format!("{} {}", it.value, escape(&it.name)))
                .collect::<Vec<_>>()
                .join(", "),
            None => format!("array of {}", v.len),
        };
        let _ = writeln!(
            s,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{values}</td></tr>",
            escape(&v.name),
            v.vr,
            v.ty.xml_name()
        );
    }
    s.push_str("</table>\n");
    let html = html_2.replacen("— FMI 2.0 FMU (", "— FMI 3.0 FMU (", 1);
    let html = html.replacen(
        &format!("GUID <code>{}</code>", escape(guid_2)),
        &format!(
            "Instantiation token <code>{}</code>",
            escape(view.extras.instantiation_token)
        ),
        1,
    );
    match html.find("<h2>") {
        Some(i) => format!("{}{s}{}", &html[..i], &html[i..]),
        None => html + &s,
    }
}
