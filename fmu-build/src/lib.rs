//! The parts of `fmu-build` that its tests use too: reading what a packaged binary needs of
//! the machine that loads it ([`inspect`]).

pub mod inspect;
