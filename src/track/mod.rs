//! The track: a rail on discrete pads, sleepers, ballast and subgrade (phase 1 of issue 28).
//!
//! # Model
//! The rail is a finite element beam over N sleeper bays of spacing d, `elements_per_bay`
//! elements per bay. Under each sleeper hangs Zhai's support chain (W. M. Zhai, K. Y. Wang,
//! J. H. Lin, J. Sound Vib. 270 (2004) 673–683): rail pad k_p, c_p → sleeper mass m_s →
//! ballast k_b, c_b → ballast mass m_b → subgrade k_f, c_f → ground, the neighbouring ballast
//! masses coupled by shear springs k_w and dampers c_w. The matrices M, C, K are assembled
//! banded ([`banded`]); a vertical load F at x enters through the rail's shape functions,
//! f = −F·N(x)ᵀ, and the rail displacement under it is w(x) = N(x)·q.
//!
//! # Beam theory: Timoshenko for UIC60
//! The wheel–rail contact excites the track up to the pinned–pinned mode (about 1 kHz for
//! UIC60 at 0.6 m) and beyond. There the bending wavelength (2d = 1.2 m) is only ~7 rail
//! heights, and shear deformation and rotary inertia lower the pinned–pinned frequency by 25 %
//! (1067 Hz for a Timoshenko UIC60 against 1420 Hz for an Euler–Bernoulli one,
//! [`analytic`]). The two theories already part by 3 % in the free rail's wavenumber at the
//! 215-Hz wheelset mode (1.4 % at 100 Hz, 7 % at 500 Hz), and shear adds 5 % to the static
//! point deflection on a Winkler foundation (the checks print these). The UIC60 preset is
//! therefore a Timoshenko beam: linear elements in w and the section rotation ψ, shear
//! integrated at the element midpoint so that it does not lock; their error falls as h².
//! Euler–Bernoulli (cubic Hermite elements) is kept for TTB-2D's input (its rail is given by
//! E, I and ρA only) and for the closed forms.
//!
//! # Stepping
//! Under moving loads the state advances with Newmark's average-acceleration rule
//! ([`MovingLoadStepper`]: second order, unconditionally stable, no numerical damping), the
//! effective stiffness factorised once; [`AlphaStepper`] is the generalised-α rule, which damps
//! the modes the step does not resolve. Their convergence with the step is measured in the
//! tests and in docs/track.md (on the discrete track it is second order only once the step
//! resolves the rail's 5-kHz shear cut-off).
//!
//! * [`params`] — the constants, the two presets (UIC60/Zhai, TTB-2D's), the support
//!   variations along the track ([`SupportVariation`]: transition, soft spot, hanging
//!   sleeper), validation;
//! * [`model`] — the mesh, the assembly, the receptance, the moving-load steppers, the base
//!   (deck) coupling;
//! * [`analytic`] — the closed forms the checks compare with;
//! * [`banded`] — banded matrices and their LU factors;
//! * [`wheelsets`] — wheelsets on the rail through the Hertz contact, stepped with the track.

pub mod analytic;
pub mod banded;
pub mod model;
pub mod params;
pub mod wheelsets;

pub use model::{AlphaStepper, MovingLoadStepper, Support, Track};
pub use params::{
    BeamTheory, Foundation, RailEnds, RailParams, SupportParams, SupportVariation, TrackParams,
};

#[cfg(test)]
mod tests;
