//! A writer's claim on its file: while a [`Writer`](super::Writer) is alive no other one
//! takes the same file (a second `vibrobed run -o` it with `--force`, or a `--resume` of a
//! run that is still going). HDF5's own file lock cannot say this, since a writer in SWMR
//! mode releases it so that readers can open the file.
//!
//! The claim is an open-file-description lock (Linux's `F_OFD_SETLK`) on the file's first
//! byte, taken through a descriptor of its own: the kernel drops it when the process dies,
//! even by SIGKILL, and it neither meets HDF5's `flock` locks nor goes away when HDF5
//! closes its own descriptors of the file. Elsewhere than on Linux there is no claim.

use std::fs::File;
use std::path::Path;

use super::OutputError;

/// A claim held for as long as the value lives.
pub(super) struct Claim {
    _file: File,
}

/// What taking the claim found.
pub(super) enum Taken {
    Claim(Claim),
    /// Another process (a running writer) holds it.
    Held,
}

impl Claim {
    /// Claims the existing file `path`.
    pub(super) fn take(path: &Path) -> Result<Taken, OutputError> {
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(|source| OutputError::Io {
                path: path.to_path_buf(),
                context: "opening the file to claim it".into(),
                source,
            })?;
        if lock(&file) {
            Ok(Taken::Claim(Claim { _file: file }))
        } else {
            Ok(Taken::Held)
        }
    }
}

/// Whether the claim is ours: false only when another descriptor holds it (a file system
/// without such locks gives a claim that claims nothing).
#[cfg(target_os = "linux")]
fn lock(file: &File) -> bool {
    use std::os::fd::AsRawFd;
    // SAFETY: a zeroed flock is a valid value; fcntl reads it and the descriptor is open.
    let mut fl: libc::flock = unsafe { std::mem::zeroed() };
    fl.l_type = libc::F_WRLCK as _;
    fl.l_whence = libc::SEEK_SET as _;
    fl.l_start = 0;
    fl.l_len = 1;
    if unsafe { libc::fcntl(file.as_raw_fd(), libc::F_OFD_SETLK, &fl) } == 0 {
        return true;
    }
    let errno = std::io::Error::last_os_error().raw_os_error();
    !matches!(errno, Some(libc::EAGAIN | libc::EACCES))
}

#[cfg(not(target_os = "linux"))]
fn lock(_file: &File) -> bool {
    true
}
