//! The probe CSV: time first, one column per probe, headers that name the
//! quantity, the place and the unit.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Probe CSV: time first, one column per probe, headers name quantity and place.
pub struct ProbeCsv {
    file: std::io::BufWriter<std::fs::File>,
    pub path: PathBuf,
}

impl ProbeCsv {
    pub fn create(path: &Path, headers: &[String]) -> std::io::Result<ProbeCsv> {
        let mut file = std::io::BufWriter::new(crate::files::create_io(path)?);
        writeln!(file, "t [s],{}", headers.join(","))?;
        Ok(ProbeCsv { file, path: path.to_path_buf() })
    }
    /// Opens a probe CSV to go on after its first `len` bytes (a resumed
    /// run: what the killed one wrote after its checkpoint is cut).
    pub fn append(path: &Path, len: u64) -> std::io::Result<ProbeCsv> {
        let f = crate::files::reopen(path).map_err(std::io::Error::other)?;
        if f.metadata()?.len() < len {
            return Err(std::io::Error::other(format!("{}: shorter than the checkpoint's {len} bytes", path.display())));
        }
        f.set_len(len)?;
        let mut file = std::io::BufWriter::new(f);
        std::io::Seek::seek(&mut file, std::io::SeekFrom::End(0))?;
        Ok(ProbeCsv { file, path: path.to_path_buf() })
    }

    /// Its length so far, once on disk (for a checkpoint).
    pub fn synced_len(&mut self) -> std::io::Result<u64> {
        self.file.flush()?;
        self.file.get_ref().sync_data()?;
        Ok(self.file.get_ref().metadata()?.len())
    }

    pub fn row(&mut self, t: f64, v: &[f64]) -> std::io::Result<()> {
        write!(self.file, "{t:.9e}")?;
        for x in v {
            write!(self.file, ",{x:.9e}")?;
        }
        writeln!(self.file)?;
        self.file.flush()
    }
}
