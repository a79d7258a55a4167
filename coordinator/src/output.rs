//! Run outputs: probe CSV, VTK particle files with a .pvd series, PNG plots of
//! probes against reference curves, and the error summary.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A job for the [`VtkWriter`]: writes one file, names it in its error.
type VtkJob = Box<dyn FnOnce() -> Result<(), String> + Send>;

/// VTK files written off the stepping loop, in order, by one thread fed
/// through a short queue (two snapshots at most wait in memory): the ASCII
/// formatting of a snapshot costs milliseconds that the exchange need not
/// wait for. A failed write stops the writer; the next `write` or `finish`
/// reports it. `finish` (also on drop) waits for every file.
pub struct VtkWriter {
    tx: Option<std::sync::mpsc::SyncSender<VtkJob>>,
    thread: Option<std::thread::JoinHandle<Result<(), String>>>,
}

impl VtkWriter {
    pub fn new() -> Result<Self, String> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<VtkJob>(2);
        let thread = std::thread::Builder::new()
            .name("vtk-writer".into())
            .spawn(move || -> Result<(), String> {
                for job in rx {
                    job()?;
                }
                Ok(())
            })
            .map_err(|e| format!("VTK writer thread: {e}"))?;
        Ok(VtkWriter { tx: Some(tx), thread: Some(thread) })
    }

    /// Queues `job`; Err if the writer has stopped on an earlier error (that error).
    pub fn write(&mut self, job: impl FnOnce() -> Result<(), String> + Send + 'static) -> Result<(), String> {
        let sent = self.tx.as_ref().is_some_and(|tx| tx.send(Box::new(job)).is_ok());
        if sent {
            Ok(())
        } else {
            self.finish().and(Err("VTK writer stopped".into()))
        }
    }

    /// Waits for every queued file; returns the first error.
    pub fn finish(&mut self) -> Result<(), String> {
        self.tx = None;
        match self.thread.take() {
            Some(t) => t.join().map_err(|_| "VTK writer panicked".to_string())?,
            None => Ok(()),
        }
    }
}

impl Drop for VtkWriter {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// Writes one `.vtu` of points with scalar and vector point data (ASCII).
pub fn write_vtu(path: &Path, x: &[f64], y: &[f64], scalars: &[(&str, &[f64])], vectors: &[(&str, &[f64], &[f64])]) -> std::io::Result<()> {
    let n = x.len();
    let mut s = String::with_capacity(n * 64);
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    s.push_str("<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for i in 0..n {
        let _ = writeln!(s, "{} {} 0", x[i], y[i]);
    }
    s.push_str("</DataArray></Points>\n<Cells><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for i in 0..n {
        let _ = write!(s, "{i} ");
    }
    s.push_str("\n</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for i in 0..n {
        let _ = write!(s, "{} ", i + 1);
    }
    s.push_str("\n</DataArray><DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for _ in 0..n {
        s.push_str("1 ");
    }
    s.push_str("\n</DataArray></Cells>\n<PointData>\n");
    for (name, v) in scalars {
        let _ = writeln!(s, "<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">");
        for a in v.iter() {
            let _ = write!(s, "{a} ");
        }
        s.push_str("\n</DataArray>\n");
    }
    for (name, vx, vy) in vectors {
        let _ = writeln!(s, "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">");
        for i in 0..vx.len() {
            let _ = write!(s, "{} {} 0 ", vx[i], vy[i]);
        }
        s.push_str("\n</DataArray>\n");
    }
    s.push_str("</PointData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    std::fs::write(path, s)
}

/// A ParaView .pvd time series.
#[derive(Default)]
pub struct Pvd {
    entries: Vec<(f64, String)>,
}

impl Pvd {
    pub fn push(&mut self, t: f64, file: &str) {
        self.entries.push((t, file.to_string()));
    }
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
        for (t, f) in &self.entries {
            let _ = writeln!(s, "<DataSet timestep=\"{t}\" file=\"{f}\"/>");
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        std::fs::write(path, s)
    }
}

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

/// Linear interpolation of a sampled series at t (clamped at the ends).
pub fn interp(ts: &[f64], vs: &[f64], t: f64) -> f64 {
    if ts.is_empty() {
        return f64::NAN;
    }
    if t <= ts[0] {
        return vs[0];
    }
    for k in 1..ts.len() {
        if ts[k] >= t {
            let w = (t - ts[k - 1]) / (ts[k] - ts[k - 1]).max(1e-300);
            return vs[k - 1] + w * (vs[k] - vs[k - 1]);
        }
    }
    *vs.last().unwrap()
}

/// How a probe compares with a reference curve.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub probe: String,
    pub reference: String,
    /// Largest |value| of ours and of the reference over the reference's time span.
    pub peak: f64,
    pub peak_ref: f64,
    pub t_peak: f64,
    pub t_peak_ref: f64,
    /// RMS of (ours - reference) at the reference's times within our run.
    pub rms: f64,
}

pub fn compare(probe: &str, label: &str, ts: &[f64], vs: &[f64], reference: &[(f64, f64)]) -> Option<Comparison> {
    let t_end = *ts.last()?;
    let refs: Vec<(f64, f64)> = reference.iter().copied().filter(|(t, _)| *t >= ts[0] && *t <= t_end).collect();
    if refs.is_empty() {
        return None;
    }
    let (t0, t1) = (refs[0].0, refs.last().unwrap().0);
    let (mut peak, mut t_peak) = (0.0f64, 0.0);
    for (t, v) in ts.iter().zip(vs) {
        if *t >= t0 && *t <= t1 && v.abs() > peak.abs() {
            peak = *v;
            t_peak = *t;
        }
    }
    let (mut peak_ref, mut t_peak_ref) = (0.0f64, 0.0);
    for &(t, v) in &refs {
        if v.abs() > peak_ref.abs() {
            peak_ref = v;
            t_peak_ref = t;
        }
    }
    let rms = (refs.iter().map(|&(t, v)| (interp(ts, vs, t) - v).powi(2)).sum::<f64>() / refs.len() as f64).sqrt();
    Some(Comparison { probe: probe.into(), reference: label.into(), peak, peak_ref, t_peak, t_peak_ref, rms })
}

/// PNG plot of one probe against its reference curves.
/// Registers a system TrueType font for plot text once (DejaVu Sans on Debian).
pub fn ensure_font() -> Result<(), String> {
    static FONT: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    FONT.get_or_init(|| {
        let candidates = ["/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf", "/usr/share/fonts/dejavu/DejaVuSans.ttf"];
        for c in candidates {
            if let Ok(bytes) = std::fs::read(c) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                return plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, bytes).map_err(|_| format!("{c}: not a usable font"));
            }
        }
        Err("no TrueType font found for plot text (install fonts-dejavu-core)".into())
    })
    .clone()
}

pub fn plot(path: &Path, title: &str, ylabel: &str, ts: &[f64], vs: &[f64], refs: &[(String, Vec<(f64, f64)>)]) -> Result<(), String> {
    use plotters::prelude::*;
    ensure_font()?;
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let all_t = ts.iter().copied().chain(refs.iter().flat_map(|r| r.1.iter().map(|p| p.0)));
    let all_v = vs.iter().copied().chain(refs.iter().flat_map(|r| r.1.iter().map(|p| p.1)));
    let (tmin, tmax) = all_t.fold((f64::MAX, f64::MIN), |(a, b), t| (a.min(t), b.max(t)));
    let (vmin, vmax) = all_v.filter(|v| v.is_finite()).fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    let pad = ((vmax - vmin) * 0.08).max(1e-12);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(tmin..tmax.max(tmin + 1e-12), (vmin - pad)..(vmax + pad))
        .map_err(|e| e.to_string())?;
    chart.configure_mesh().x_desc("t").y_desc(ylabel).draw().map_err(|e| e.to_string())?;
    chart
        .draw_series(LineSeries::new(ts.iter().copied().zip(vs.iter().copied()), BLUE.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label("cosim")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    let colors = [RED, BLACK, GREEN, MAGENTA];
    for (k, (label, pts)) in refs.iter().enumerate() {
        let c = colors[k % colors.len()];
        chart.draw_series(pts.iter().map(|&(t, v)| Circle::new((t, v), 3, c.filled()))).map_err(|e| e.to_string())?.label(label.as_str()).legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}
