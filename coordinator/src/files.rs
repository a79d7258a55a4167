//! Files the coordinator reads and writes, opened so that a careless or
//! hostile path cannot redirect or stall it: inputs must be regular files
//! (a FIFO would block the reader for ever, a device such as /dev/zero would
//! grow it without end) of a bounded size; outputs are created as regular
//! files without following a symbolic link at their name (which would
//! overwrite the link's target) and never opened on a FIFO or a device.

use std::fs::File;
use std::io::Read;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

/// The largest case file read, bytes (the shipped ones are a few kB).
pub const CASE_MAX_BYTES: u64 = 16 << 20;

/// The largest checkpoint read, bytes (a million-particle fluid's state is
/// some 200 MB).
pub const CHECKPOINT_MAX_BYTES: u64 = 16 << 30;

/// Opens `path` for reading if it is a regular file (symbolic links
/// followed) of at most `max` bytes; its length.
pub fn open_regular(path: &Path, max: u64) -> Result<(File, u64), String> {
    let shown = path.display();
    // Checked before opening: opening a FIFO for reading blocks until a writer comes.
    let meta = std::fs::metadata(path).map_err(|e| format!("{shown}: {e}"))?;
    if !meta.is_file() {
        return Err(format!("{shown}: not a regular file ({})", kind(&meta)));
    }
    // O_NONBLOCK: should the name be swapped for a FIFO between the two calls, the open does not wait.
    let f = std::fs::OpenOptions::new().read(true).custom_flags(libc::O_NONBLOCK).open(path).map_err(|e| format!("{shown}: {e}"))?;
    let meta = f.metadata().map_err(|e| format!("{shown}: {e}"))?;
    if !meta.is_file() {
        return Err(format!("{shown}: not a regular file ({})", kind(&meta)));
    }
    if meta.len() > max {
        return Err(format!("{shown}: {} bytes, more than the {} this file may have", meta.len(), max));
    }
    Ok((f, meta.len()))
}

/// The bytes of a regular file of at most `max` bytes.
pub fn read_regular(path: &Path, max: u64) -> Result<Vec<u8>, String> {
    let (f, len) = open_regular(path, max)?;
    let mut out = Vec::with_capacity(len as usize);
    // `take`: a file that grows while it is read is still read only to `max`.
    f.take(max + 1).read_to_end(&mut out).map_err(|e| format!("{}: {e}", path.display()))?;
    if out.len() as u64 > max {
        return Err(format!("{}: grew past the {max} bytes this file may have while it was read", path.display()));
    }
    Ok(out)
}

/// The text of a regular UTF-8 file of at most `max` bytes.
pub fn read_regular_text(path: &Path, max: u64) -> Result<String, String> {
    String::from_utf8(read_regular(path, max)?).map_err(|e| format!("{}: not UTF-8 text: {e}", path.display()))
}

fn kind(m: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = m.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_symlink() {
        "a symbolic link"
    } else {
        "not a file"
    }
}

/// Refuses an output name that is a symbolic link, a FIFO, a device or a
/// directory (a regular file there is replaced): for writers that open the
/// path themselves (the plotting crate's).
pub fn check_output(path: &Path) -> Result<(), String> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if !m.file_type().is_file() => Err(format!(
            "{}: is {}, not a regular file: cosim writes its outputs only as regular files (remove it, or choose another --out)",
            path.display(),
            kind(&m)
        )),
        _ => Ok(()),
    }
}

/// Creates (or truncates) the output file `path`: never through a symbolic
/// link at its name, never on a FIFO or a device.
pub fn create(path: &Path) -> Result<File, String> {
    check_output(path)?;
    // O_NOFOLLOW and O_NONBLOCK close the window between the check and the
    // open: a link put there in between fails the open, a FIFO does not block it.
    let f = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let m = f.metadata().map_err(|e| format!("{}: {e}", path.display()))?;
    if !m.is_file() {
        return Err(format!("{}: is {}, not a regular file", path.display(), kind(&m)));
    }
    Ok(f)
}

/// Writes `bytes` to the output file `path` whole ([`create`]).
pub fn write(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), String> {
    use std::io::Write;
    let mut f = create(path)?;
    f.write_all(bytes.as_ref()).map_err(|e| format!("{}: {e}", path.display()))
}

/// [`create`] for writers of `std::io::Result`.
pub fn create_io(path: &Path) -> std::io::Result<File> {
    create(path).map_err(std::io::Error::other)
}

/// [`write`] for writers of `std::io::Result`.
pub fn write_io(path: &Path, bytes: impl AsRef<[u8]>) -> std::io::Result<()> {
    write(path, bytes).map_err(std::io::Error::other)
}

/// Opens the existing output file `path` for writing (a resumed run's probe
/// CSV), on the same terms as [`create`].
pub fn reopen(path: &Path) -> Result<File, String> {
    check_output(path)?;
    let f = std::fs::OpenOptions::new().write(true).custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK).open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let m = f.metadata().map_err(|e| format!("{}: {e}", path.display()))?;
    if !m.is_file() {
        return Err(format!("{}: is {}, not a regular file", path.display(), kind(&m)));
    }
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A link at an output's name is refused and its target left as it was;
    /// a FIFO is refused as an input and as an output without blocking; a
    /// device is not read; a file over its bound is refused by its size.
    #[test]
    fn links_fifos_and_devices_are_refused() {
        let dir = std::env::temp_dir().join(format!("cosim-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("target.txt");
        std::fs::write(&target, "keep").unwrap();
        let link = dir.join("out.csv");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let e = write(&link, "overwritten").unwrap_err();
        assert!(e.contains("symbolic link"), "{e}");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
        let fifo = dir.join("fifo");
        let _ = std::fs::remove_file(&fifo);
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        assert!(read_regular(&fifo, 100).unwrap_err().contains("FIFO"));
        assert!(create(&fifo).unwrap_err().contains("FIFO"));
        assert!(read_regular(Path::new("/dev/zero"), 100).unwrap_err().contains("device"));
        assert!(read_regular(&target, 3).unwrap_err().contains("more than the 3"));
        assert_eq!(read_regular(&target, 4).unwrap(), b"keep");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
