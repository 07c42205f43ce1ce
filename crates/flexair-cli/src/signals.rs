//! Ctrl-C (SIGINT) and SIGTERM during a simulation: the first signal sets a flag the run
//! checks before every step, so the run stops at the next step, the log is finished with an
//! `interrupted` event and the command exits with status 130; a second signal exits at once
//! (the log is then torn and `flexair log recover` rescues its complete chunks).

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

/// Install the handler (once per process) and hand back the flag it sets. If no handler can be
/// installed (another one is already in place), the signals keep their default action.
pub fn stop_flag() -> &'static AtomicBool {
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::Relaxed) {
            std::process::exit(130);
        }
    });
    &STOP
}
