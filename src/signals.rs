//! SIGINT and SIGTERM: a run asked to stop writes its checkpoint at the end of the step it
//! is in and exits with 128 + the signal. Every long phase polls [`requested`]: the time
//! loop between steps, the DEM substeps of a step that has run for more than
//! [`LONG_STEP_S`], and the generation of an assembly.

use std::sync::atomic::{AtomicI32, Ordering};

/// The signal that asked this process to stop (0: none).
static STOP_SIGNAL: AtomicI32 = AtomicI32::new(0);

/// A step that has run this long (s of wall time) is abandoned when a signal comes, and
/// the run stops at the state before it, instead of finishing the step first.
pub const LONG_STEP_S: f64 = 0.5;

extern "C" fn on_signal(signal: libc::c_int) {
    STOP_SIGNAL.store(signal, Ordering::SeqCst);
}

/// Installs the handlers of SIGINT and SIGTERM (idempotent).
pub fn install() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

/// Runs `work` with the handlers of [`install`], inside a host that has its own (the
/// Python API): an earlier request is forgotten first, and the host's handlers are put
/// back afterwards with the request `work` answered forgotten too.
pub fn with_handlers<R>(work: impl FnOnce() -> R) -> R {
    STOP_SIGNAL.store(0, Ordering::SeqCst);
    // SAFETY: as in `install`; the handlers put back are the ones that were installed.
    let saved = unsafe {
        [
            libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t),
            libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t),
        ]
    };
    let r = work();
    unsafe {
        libc::signal(libc::SIGINT, saved[0]);
        libc::signal(libc::SIGTERM, saved[1]);
    }
    STOP_SIGNAL.store(0, Ordering::SeqCst);
    r
}

/// The signal that asked this process to stop, if one did.
pub fn requested() -> Option<i32> {
    match STOP_SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// The error of work abandoned because a signal asked to stop: the process then exits with
/// 128 + the signal (130 for SIGINT, 143 for SIGTERM), as a shell or a batch system expects
/// of an interrupted job, not 0. `during` says what was abandoned, where that is worth
/// telling (the step of a run stopped inside a long step, the assembly's generation).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StoppedBySignal {
    pub signal: i32,
    pub during: Option<String>,
}

impl std::fmt::Display for StoppedBySignal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "stopped by signal {}", self.signal)?;
        if let Some(d) = &self.during {
            write!(f, " {d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for StoppedBySignal {}

/// `Err(StoppedBySignal)` (abandoning `during`) when a signal asked this process to stop.
pub fn check(during: impl FnOnce() -> String) -> Result<(), StoppedBySignal> {
    match requested() {
        None => Ok(()),
        Some(signal) => Err(StoppedBySignal {
            signal,
            during: Some(during()),
        }),
    }
}

/// `Err(StoppedBySignal)` when a signal asked the runs of this process to stop (after
/// they wrote their checkpoints): what a command returns at its end.
pub fn stopped() -> anyhow::Result<()> {
    match requested() {
        None => Ok(()),
        Some(signal) => Err(StoppedBySignal {
            signal,
            during: None,
        }
        .into()),
    }
}
