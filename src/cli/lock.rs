//! One writer per output folder: `run`, `suite`, `suite --shard` and `merge` hold an exclusive
//! lock (`flock`) on a lock file while they write, released by the operating system when the
//! process ends however it ends. The file names its holder (pid and command); a lock file naming
//! a process that no longer holds it is stale, taken over and said so.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::Path;

/// A held lock; dropping it clears the holder's name and releases it.
pub(super) struct OutputLock {
    file: File,
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        let _ = self.file.set_len(0);
    }
}

/// Locks `path` (created if missing) for `command` ("suite", "merge", …) writing `what`.
pub(super) fn lock_file(path: &Path, command: &str, what: &Path) -> Result<OutputLock, String> {
    let mut file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(path)
        .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut holder = String::new();
    match file.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            let _ = file.read_to_string(&mut holder);
            return Err(format!(
                "{} is being written by another mjharness ({}; it holds {}): wait for it to \
                 finish, or write elsewhere",
                what.display(),
                describe(&holder),
                path.display()
            ));
        }
        Err(TryLockError::Error(e)) => return Err(format!("cannot lock {}: {e}", path.display())),
    }
    let _ = file.read_to_string(&mut holder);
    if !holder.trim().is_empty() {
        complain!(
            "note: took over a stale lock on {} ({}, which no longer runs)",
            what.display(),
            describe(&holder)
        );
    }
    let mine = format!("pid {}\n{command}\n", std::process::id());
    file.set_len(0)
        .and_then(|()| file.rewind())
        .and_then(|()| file.write_all(mine.as_bytes()))
        .and_then(|()| file.flush())
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(OutputLock { file })
}

/// Locks the folder `out` (created if missing) through `out/.mjharness.lock`.
pub(super) fn lock_output_folder(out: &Path, command: &str) -> Result<OutputLock, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    lock_file(&out.join(".mjharness.lock"), command, out)
}

/// "pid 123, `mjharness suite`" from a lock file's text.
fn describe(holder: &str) -> String {
    let mut lines = holder.lines();
    match (lines.next(), lines.next()) {
        (Some(pid), Some(command)) => format!("{pid}, `mjharness {command}`"),
        (Some(pid), None) => pid.to_string(),
        _ => "holder unknown".to_string(),
    }
}
