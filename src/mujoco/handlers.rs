//! Process-wide MuJoCo error and warning handlers, installed once at first use.
//!
//! * Errors: the C shim (`shim.c`) installs a handler that longjmps back to the guard around the
//!   engine call that raised it; see that file for why this is sound. The guard returns the message,
//!   and the safe layer turns it into [`MujocoError::Engine`](super::MujocoError::Engine) and marks
//!   the `Data` as needing a reset. MuJoCo's default handler (print, wait on stdin, `exit(1)`) is
//!   never reachable.
//! * Warnings: forwarded to the harness's `log` output instead of MuJoCo's default, which appends
//!   to `MUJOCO_LOG.TXT` in the current directory.

use std::ffi::{CStr, c_char};
use std::sync::Once;

use super::ffi;

static INSTALL: Once = Once::new();

/// Size of the buffers that receive MuJoCo's error messages.
pub(crate) const ERROR_BUFFER_LEN: usize = 1024;

/// Installs both handlers; cheap after the first call.
pub(crate) fn install() {
    INSTALL.call_once(|| {
        // SAFETY: both are plain global function-pointer stores, done once, before any other
        // MuJoCo call of this process (every entry point of this module calls `install` first).
        unsafe {
            ffi::mjh_install_error_handler();
            ffi::mju_user_warning = Some(log_warning);
        }
    });
}

extern "C" fn log_warning(message: *const c_char) {
    if message.is_null() {
        return;
    }
    // SAFETY: MuJoCo passes a NUL-terminated message that lives for the duration of the call.
    let text = unsafe { CStr::from_ptr(message) }.to_string_lossy();
    log::warn!(target: "mujoco", "{}", text.trim_end());
}

/// Turns a NUL-terminated error buffer into a `String`.
pub(crate) fn message_from_buffer(buffer: &[c_char]) -> String {
    let bytes: Vec<u8> = buffer
        .iter()
        .take_while(|&&c| c != 0)
        .map(|&c| c as u8)
        .collect();
    String::from_utf8_lossy(&bytes).trim().to_string()
}
