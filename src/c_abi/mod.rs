//! What both FMI editions' C faces share at the boundary: turning an instance pointer back into
//! its Rust value (checked by a tag), running a call on it with panics caught, freeing it, and
//! C arrays as slices. No model and no edition is named here; each edition's
//! `functions` module builds its entry points on these.

pub mod fmu_state;

use crate::fmu::base::{fail, Core, Failure, Interface, Mode, Res, Status};
use crate::fmu::faces::ModelInstance;
use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The text of a panic's payload.
pub(crate) fn panic_message(payload: &(dyn Any + Send)) -> &str {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.as_str()
    } else {
        "unknown panic payload"
    }
}

/// What an instance pointer of either edition points to: a `repr(C)` struct whose first
/// field is a `u64` tag (its [`Handle::TAG`] while alive, 0 once freed), and the model's
/// instance behind it.
pub(crate) trait Handle {
    /// The tag of a live instance of this kind.
    const TAG: u64;
    /// Clears the tag (the instance is being freed).
    fn clear_tag(&mut self);
    /// The model's instance.
    fn slave(&mut self) -> &mut dyn ModelInstance;
}

/// The instance behind `p` if it is a live one of kind `H` (its tag read first).
///
/// # Safety
/// `p` must be NULL or a pointer to a live `H` made by this library (or to at least 8
/// readable bytes: anything else is refused by its tag), used by one thread at a time.
pub(crate) unsafe fn live<'a, H: Handle>(p: *mut H) -> Option<&'a mut H> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL and, by the contract above, readable for the tag, which every `H`
    // has as its first field (repr(C)); most stale or foreign pointers are refused by it.
    if unsafe { *(p as *const u64) } != H::TAG {
        return None;
    }
    // SAFETY: a live H (its tag), the only reference during the call (one thread).
    Some(unsafe { &mut *p })
}

/// Runs `body` on the instance behind `p`, catching panics: a panic is logged and answered
/// with Error (Fatal if `fatal_on_panic`: a panic in a reset, the way out of Error), a failure
/// with the instance's failure status, an unknown pointer with Error. `name` is the edition's
/// name of the call, for the message.
///
/// # Safety
/// As [`live`].
pub(crate) unsafe fn with_handle<H: Handle>(
    p: *mut H,
    name: &str,
    fatal_on_panic: bool,
    body: impl FnOnce(&mut H) -> Res,
) -> Status {
    // SAFETY: by the contract above.
    let Some(h) = (unsafe { live(p) }) else {
        return Status::Error;
    };
    let result = catch_unwind(AssertUnwindSafe(|| body(&mut *h)));
    let core = h.slave().core_mut();
    match result {
        Ok(Ok(status)) => status,
        Ok(Err(Failure)) => core.failure_status(),
        Err(payload) => {
            let msg = panic_message(payload.as_ref());
            catch_unwind(AssertUnwindSafe(|| {
                core.on_panic(name, fatal_on_panic, msg)
            }))
            .unwrap_or(Status::Fatal)
        }
    }
}

/// Frees the instance behind `p` (NULL and foreign pointers are ignored).
///
/// # Safety
/// `p` must be NULL or made by `Box::into_raw` of a live `H` of this library, not yet freed.
pub(crate) unsafe fn free_handle<H: Handle>(p: *mut H) {
    // SAFETY: by the contract above.
    if unsafe { live(p) }.is_none() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: made by Box::into_raw; the tag is cleared first so that a later use of the
        // dangling pointer is likely to be refused.
        unsafe {
            (*p).clear_tag();
            drop(Box::from_raw(p));
        }
    }));
}

/// A slice from a C array; `None` if the pointer is NULL while `n > 0`.
///
/// # Safety
/// `p` must be NULL or point to `n` readable values that outlive the returned slice.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: non-NULL, and the caller guarantees n readable elements.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// A mutable slice from a C array; `None` if the pointer is NULL while `n > 0`.
///
/// # Safety
/// `p` must be NULL or point to `n` writable values, not aliased during the call.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: non-NULL, and the caller guarantees n writable, unaliased elements.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// Fails the call because an argument pointer is NULL (`call`: the edition's name).
pub(crate) fn null_argument(inst: &mut dyn ModelInstance, call: &str, what: &str) -> Res {
    Err(crate::fmu::base::fail!(
        inst.core_mut(),
        "{call}: {what} is NULL"
    ))
}

/// True if an edition's state table allows a function (`belongs_to`: the interface it belongs
/// to, if only one; `allowed`: its mask of [`Mode::bit`]s) in mode `m` of an instance of
/// `interface`.
#[inline(always)]
pub(crate) fn table_allows(
    belongs_to: Option<Interface>,
    allowed: u16,
    interface: Interface,
    m: Mode,
) -> bool {
    !matches!(belongs_to, Some(i) if i != interface) && allowed & m.bit() != 0
}

/// The failure of an edition's sequence check (`name`: its name of the function, `state`: its
/// name of the instance's state): the message for a call of the other interface or in the
/// wrong state; the instance enters Error.
#[cold]
#[inline(never)]
pub(crate) fn refuse_call(
    core: &mut Core,
    name: &str,
    belongs_to: Option<Interface>,
    state: &str,
) -> Failure {
    if let Some(iface) = belongs_to.filter(|&i| i != core.interface()) {
        let own = core.interface().name();
        return fail!(
            core,
            "{name} is a {} function, and this instance was instantiated for {own}",
            iface.name()
        );
    }
    fail!(core, "Illegal call sequence: {name} in state {state}")
}
