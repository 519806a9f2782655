//! What FMI 2.0's C pointers point to.
//!
//! * An `fmi2Component` is a `Box<Component>`: a tag (checked on every call, so a stale or
//!   foreign pointer is usually refused rather than used) and the model layer's [`Model`], an
//!   enum with one variant per model ([`crate::fmu::registry`]).
//! * An `fmi2FMUstate` is a `Box<FmuState>` of [`crate::c_abi::fmu_state`], as in FMI 3.0.

use crate::c_abi::Handle;
use crate::fmu::faces::ModelInstance;
use crate::fmu::registry::Model;

/// Tag of a live [`Component`] (its first field).
pub(crate) const COMPONENT_TAG: u64 = 0x5241_494c_5645_4831;

/// What an `fmi2Component` points to.
#[repr(C)]
pub struct Component {
    /// [`COMPONENT_TAG`] while alive, 0 once freed.
    pub(crate) tag: u64,
    /// The instance.
    pub model: Model,
    /// Booleans on their way between `fmi2Boolean` and the model layer's `bool`, reused.
    pub(crate) bools: Vec<bool>,
}

impl Component {
    /// A live component.
    pub fn new(model: Model) -> Self {
        Component {
            tag: COMPONENT_TAG,
            model,
            bools: Vec::new(),
        }
    }
}

impl Handle for Component {
    const TAG: u64 = COMPONENT_TAG;
    fn clear_tag(&mut self) {
        self.tag = 0;
    }
    fn slave(&mut self) -> &mut dyn ModelInstance {
        self.model.slave()
    }
}
