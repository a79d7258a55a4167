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
        let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(file, "t [s],{}", headers.join(","))?;
        Ok(ProbeCsv { file, path: path.to_path_buf() })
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
