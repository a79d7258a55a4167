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

/// How the `.vtu` files hold their numbers (`run.vtk_format`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VtkFormat {
    /// Raw little-endian bytes appended after the XML (VTK's "appended raw"):
    /// exact, about three quarters of the ASCII size, and fast to write and to read.
    Binary,
    /// Decimal text (shortest round-trip form, so also exact), readable by eye.
    Ascii,
}

/// Writes one `.vtu` of points (each its own vertex cell) with scalar and
/// vector point data.
pub fn write_vtu(path: &Path, format: VtkFormat, x: &[f64], y: &[f64], scalars: &[(&str, &[f64])], vectors: &[(&str, &[f64], &[f64])]) -> std::io::Result<()> {
    match format {
        VtkFormat::Ascii => std::fs::write(path, vtu_ascii(x, y, scalars, vectors)),
        VtkFormat::Binary => std::fs::write(path, vtu_binary(x, y, scalars, vectors)),
    }
}

fn vtu_ascii(x: &[f64], y: &[f64], scalars: &[(&str, &[f64])], vectors: &[(&str, &[f64], &[f64])]) -> String {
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
    s
}

/// Appends one array of appended raw data (its UInt64 byte count, then
/// `count` values of `W` bytes each) to `data`; returns its offset.
fn append_array<const W: usize>(data: &mut Vec<u8>, count: usize, values: impl Iterator<Item = [u8; W]>) -> usize {
    let at = data.len();
    data.extend_from_slice(&((count * W) as u64).to_le_bytes());
    values.for_each(|v| data.extend_from_slice(&v));
    debug_assert_eq!(data.len(), at + 8 + count * W);
    at
}

/// (x, y, 0) triples, little-endian.
fn xyz<'a>(x: &'a [f64], y: &'a [f64]) -> impl Iterator<Item = [u8; 8]> + 'a {
    x.iter().zip(y).flat_map(|(a, b)| [a.to_le_bytes(), b.to_le_bytes(), 0f64.to_le_bytes()])
}

/// The same file with every array in one appended raw block: each array is
/// a UInt64 byte count followed by its values, little-endian, at the
/// `offset` its DataArray names (counted from the byte after the `_`).
fn vtu_binary(x: &[f64], y: &[f64], scalars: &[(&str, &[f64])], vectors: &[(&str, &[f64], &[f64])]) -> Vec<u8> {
    let n = x.len();
    let mut xml = String::new();
    let mut data = Vec::new();
    let array = |xml: &mut String, kind: &str, name: &str, components: usize, at: usize| {
        let name = if name.is_empty() { String::new() } else { format!(" Name=\"{name}\"") };
        let components = if components > 1 { format!(" NumberOfComponents=\"{components}\"") } else { String::new() };
        let _ = writeln!(xml, "<DataArray type=\"{kind}\"{name}{components} format=\"appended\" offset=\"{at}\"/>");
    };
    let _ = writeln!(
        xml,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    xml.push_str("<Points>\n");
    let at = append_array(&mut data, 3 * n, xyz(x, y));
    array(&mut xml, "Float64", "", 3, at);
    xml.push_str("</Points>\n<Cells>\n");
    let at = append_array(&mut data, n, (0..n as i64).map(i64::to_le_bytes));
    array(&mut xml, "Int64", "connectivity", 1, at);
    let at = append_array(&mut data, n, (1..=n as i64).map(i64::to_le_bytes));
    array(&mut xml, "Int64", "offsets", 1, at);
    // Cell type 1: a vertex.
    let at = append_array(&mut data, n, std::iter::repeat_n([1u8], n));
    array(&mut xml, "UInt8", "types", 1, at);
    xml.push_str("</Cells>\n<PointData>\n");
    for (name, v) in scalars {
        let at = append_array(&mut data, v.len(), v.iter().map(|a| a.to_le_bytes()));
        array(&mut xml, "Float64", name, 1, at);
    }
    for (name, vx, vy) in vectors {
        let at = append_array(&mut data, 3 * vx.len(), xyz(vx, vy));
        array(&mut xml, "Float64", name, 3, at);
    }
    xml.push_str("</PointData>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_");
    let mut out = xml.into_bytes();
    out.extend_from_slice(&data);
    out.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    out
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

/// Where a probe lies against the band of two or more reference curves
/// (probe key `band`): at each time of the first reference up to the peak of
/// the references' mean, is ours within [min - tolerance, max + tolerance] of
/// the references there? Issue 5's goal for the obstacle (paper 5.5).
#[derive(Clone, Debug)]
pub struct BandCheck {
    pub probe: String,
    pub references: usize,
    pub tolerance: f64,
    /// The peak of the references' mean: its time and value.
    pub t_peak_ref: f64,
    pub peak_ref: f64,
    /// Reference times up to that peak within our run, and how many of them
    /// ours lies in the band at.
    pub of: usize,
    pub inside: usize,
    /// Each miss: the reference time, and the shift of our curve in time that
    /// brings it into the band there (positive: ours gets there later), or
    /// None beyond 20 ms.
    pub misses: Vec<(f64, Option<f64>)>,
    /// The band at those times: (t, min - tolerance, max + tolerance), for the plot.
    pub envelope: Vec<(f64, f64, f64)>,
}

pub fn band(probe: &str, ts: &[f64], vs: &[f64], refs: &[&[(f64, f64)]], tolerance: f64) -> Option<BandCheck> {
    let (t0, t_end) = (*ts.first()?, *ts.last()?);
    let curves: Vec<(Vec<f64>, Vec<f64>)> = refs.iter().map(|r| r.iter().copied().unzip()).collect();
    // The references at the first one's times, within every curve's span.
    let lo = curves.iter().map(|c| c.0.first().copied().unwrap_or(f64::MAX)).fold(f64::MIN, f64::max);
    let hi = curves.iter().map(|c| c.0.last().copied().unwrap_or(f64::MIN)).fold(f64::MAX, f64::min);
    let at: Vec<(f64, Vec<f64>)> = curves.first()?.0.iter().filter(|&&t| t >= lo && t <= hi).map(|&t| (t, curves.iter().map(|(rt, rv)| interp(rt, rv, t)).collect())).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mut kp = 0;
    for (k, (_, v)) in at.iter().enumerate() {
        if mean(v) > mean(&at[kp].1) {
            kp = k;
        }
    }
    let (t_peak_ref, peak_ref) = (at.get(kp)?.0, mean(&at[kp].1));
    let (mut inside, mut of, mut misses, mut envelope) = (0, 0, Vec::new(), Vec::new());
    for (t, v) in at.iter().filter(|(t, _)| *t <= t_peak_ref && *t >= t0 && *t <= t_end) {
        of += 1;
        let lo = v.iter().cloned().fold(f64::MAX, f64::min) - tolerance;
        let hi = v.iter().cloned().fold(f64::MIN, f64::max) + tolerance;
        envelope.push((*t, lo, hi));
        let within = |s: f64| (lo..=hi).contains(&interp(ts, vs, s));
        if within(*t) {
            inside += 1;
        } else {
            // The smallest shift, in steps of 0.1 ms, that brings ours into the band.
            let lag = (1..=200).flat_map(|k| [k as f64 * 1e-4, -(k as f64) * 1e-4]).find(|d| within(t + d));
            misses.push((*t, lag));
        }
    }
    Some(BandCheck { probe: probe.into(), references: refs.len(), tolerance, t_peak_ref, peak_ref, of, inside, misses, envelope })
}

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

/// PNG plot of one probe against its reference curves, with their band
/// (probe key `band`) shaded where it was checked and the analytical value
/// (probe key `expect`) as a line.
pub fn plot(path: &Path, title: &str, ylabel: &str, ts: &[f64], vs: &[f64], refs: &[(String, Vec<(f64, f64)>)], band: Option<&BandCheck>, expect: Option<f64>) -> Result<(), String> {
    use plotters::prelude::*;
    ensure_font()?;
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let all_t = ts.iter().copied().chain(refs.iter().flat_map(|r| r.1.iter().map(|p| p.0)));
    let all_v = vs.iter().copied().chain(refs.iter().flat_map(|r| r.1.iter().map(|p| p.1))).chain(expect);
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
    if let Some(b) = band.filter(|b| b.envelope.len() >= 2) {
        let outline: Vec<(f64, f64)> = b.envelope.iter().map(|e| (e.0, e.1)).chain(b.envelope.iter().rev().map(|e| (e.0, e.2))).collect();
        let shade = RGBColor(255, 200, 120);
        chart
            .draw_series(std::iter::once(Polygon::new(outline, shade.mix(0.5).filled())))
            .map_err(|e| e.to_string())?
            .label(format!("references' band +-{} to the peak of their mean: in it at {} of {}", b.tolerance, b.inside, b.of))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], shade.mix(0.5).filled()));
    }
    chart
        .draw_series(LineSeries::new(ts.iter().copied().zip(vs.iter().copied()), BLUE.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label("cosim")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    if let Some(e) = expect {
        chart
            .draw_series(LineSeries::new([(tmin, e), (tmax, e)], BLACK.stroke_width(1)))
            .map_err(|e| e.to_string())?
            .label(format!("expected (analytical): {e}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
    }
    let colors = [RED, BLACK, GREEN, MAGENTA];
    for (k, (label, pts)) in refs.iter().enumerate() {
        let c = colors[k % colors.len()];
        chart.draw_series(pts.iter().map(|&(t, v)| Circle::new((t, v), 3, c.filled()))).map_err(|e| e.to_string())?.label(label.as_str()).legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `(Name, values)` of every DataArray of an appended raw `.vtu`, read
    /// back from the byte counts and offsets the XML names (the points as "").
    fn read_binary(file: &[u8]) -> Vec<(String, Vec<u8>)> {
        let start = file.windows(2).position(|w| w == b"\n_").expect("appended data") + 2;
        let xml = std::str::from_utf8(&file[..start]).unwrap();
        let attr = |tag: &str, key: &str| tag.split(&format!(" {key}=\"")).nth(1).map(|r| r[..r.find('"').unwrap()].to_string());
        xml.split("<DataArray")
            .skip(1)
            .map(|tag| {
                let at = start + attr(tag, "offset").unwrap().parse::<usize>().unwrap();
                let len = u64::from_le_bytes(file[at..at + 8].try_into().unwrap()) as usize;
                (attr(tag, "Name").unwrap_or_default(), file[at + 8..at + 8 + len].to_vec())
            })
            .collect()
    }

    fn f64s(bytes: &[u8]) -> Vec<f64> {
        bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect()
    }

    /// Two references, 0 and 2 u / ms, to a peak of their mean 3 at t = 3 ms
    /// (then falling), tolerance 0.5: a curve at their mean is in the band at
    /// all four times to the peak; one that rises 1 ms late misses at t = 0,
    /// where it is in the band only 0.75 ms later.
    #[test]
    fn band_counts_the_reference_times_to_the_peak_of_their_mean() {
        let ms = 1e-3;
        let a: Vec<(f64, f64)> = (0..6).map(|k| (k as f64 * ms, if k <= 3 { 0.0 } else { -1.0 })).collect();
        let b: Vec<(f64, f64)> = (0..6).map(|k| (k as f64 * ms, if k <= 3 { 2.0 * k as f64 } else { 0.0 })).collect();
        let ts: Vec<f64> = (0..=500).map(|k| k as f64 * 0.01 * ms).collect();
        let on: Vec<f64> = ts.iter().map(|&t| (t / ms).min(3.0)).collect();
        let c = band("u", &ts, &on, &[&a, &b], 0.5).unwrap();
        assert_eq!((c.inside, c.of, c.t_peak_ref, c.peak_ref), (4, 4, 3.0 * ms, 3.0));
        assert!(c.misses.is_empty());
        let late: Vec<f64> = ts.iter().map(|&t| (2.0 * (t / ms - 1.0)).clamp(-1.0, 6.0)).collect();
        let c = band("u", &ts, &late, &[&a, &b], 0.5).unwrap();
        assert_eq!((c.inside, c.of), (3, 4));
        assert_eq!(c.misses.len(), 1);
        let (t, lag) = c.misses[0];
        assert_eq!(t, 0.0);
        assert!((lag.unwrap() - 0.75 * ms).abs() <= 0.1 * ms, "{lag:?}"); // found in steps of 0.1 ms
    }

    #[test]
    fn binary_vtu_holds_every_array_exactly_as_the_ascii_one_does() {
        let (x, y) = ([0.1, -0.0, 1e-300, 3.0], [2.5, 1.0 / 3.0, -7.25e12, 0.0]);
        let p = [101325.0, -0.5, f64::MIN_POSITIVE, 1.0];
        let (vx, vy) = ([1.0, 2.0, 3.0, 4.0], [-1.0, -2.0, -3.0, 5e-324]);
        let dir = std::env::temp_dir().join(format!("cosim-vtu-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (bin, asc) = (dir.join("b.vtu"), dir.join("a.vtu"));
        write_vtu(&bin, VtkFormat::Binary, &x, &y, &[("pressure", &p)], &[("velocity", &vx, &vy)]).unwrap();
        write_vtu(&asc, VtkFormat::Ascii, &x, &y, &[("pressure", &p)], &[("velocity", &vx, &vy)]).unwrap();
        let arrays = read_binary(&std::fs::read(&bin).unwrap());
        let names: Vec<&str> = arrays.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["", "connectivity", "offsets", "types", "pressure", "velocity"]);
        let triples = |a: &[f64], b: &[f64]| a.iter().zip(b).flat_map(|(&u, &v)| [u, v, 0.0]).map(f64::to_bits).collect::<Vec<_>>();
        let bits = |v: Vec<f64>| v.into_iter().map(f64::to_bits).collect::<Vec<_>>();
        assert_eq!(bits(f64s(&arrays[0].1)), triples(&x, &y));
        let ints = |b: &[u8]| b.chunks_exact(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect::<Vec<_>>();
        assert_eq!(ints(&arrays[1].1), [0, 1, 2, 3]);
        assert_eq!(ints(&arrays[2].1), [1, 2, 3, 4]);
        assert_eq!(arrays[3].1, [1u8; 4]);
        assert_eq!(bits(f64s(&arrays[4].1)), bits(p.to_vec()));
        assert_eq!(bits(f64s(&arrays[5].1)), triples(&vx, &vy));
        // The ASCII file's numbers are the same values, to the bit.
        let text = std::fs::read_to_string(&asc).unwrap();
        let block = |name: &str| {
            let from = text.find(&format!("Name=\"{name}\"")).unwrap();
            let body = &text[from..][text[from..].find('>').unwrap() + 1..];
            body[..body.find('<').unwrap()].split_whitespace().map(|v| v.parse::<f64>().unwrap().to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(block("pressure"), bits(p.to_vec()));
        assert_eq!(block("velocity"), triples(&vx, &vy));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
