//! VTK particle files (`.vtu`, binary or ASCII, exact either way) with a
//! ParaView `.pvd` series, written off the stepping loop.

pub use crate::case::VtkFormat;
use std::fmt::Write as _;
use std::path::Path;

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
/// Writes one `.vtu` of points (each its own vertex cell) with scalar and
/// vector point data.
/// Points and vectors are their three components' arrays; an empty z (a
/// 2-D run's) writes 0.
pub fn write_vtu(path: &Path, format: VtkFormat, x: Xyz, scalars: &[(&str, &[f64])], vectors: &[(&str, Xyz)]) -> std::io::Result<()> {
    match format {
        VtkFormat::Ascii => crate::files::write_io(path, vtu_ascii(x, scalars, vectors)),
        VtkFormat::Binary => crate::files::write_io(path, vtu_binary(x, scalars, vectors)),
    }
}

/// A vector field's x, y and z arrays (z empty in 2-D).
pub type Xyz<'a> = [&'a [f64]; 3];

#[inline]
fn z_at(c: &[f64], i: usize) -> f64 {
    c.get(i).copied().unwrap_or(0.0)
}

fn vtu_ascii([x, y, z]: Xyz, scalars: &[(&str, &[f64])], vectors: &[(&str, Xyz)]) -> String {
    let n = x.len();
    let mut s = String::with_capacity(n * 64);
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    s.push_str("<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for i in 0..n {
        let _ = writeln!(s, "{} {} {}", x[i], y[i], z_at(z, i));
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
    for (name, [vx, vy, vz]) in vectors {
        let _ = writeln!(s, "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">");
        for i in 0..vx.len() {
            let _ = write!(s, "{} {} {} ", vx[i], vy[i], z_at(vz, i));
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

/// (x, y, z) triples, little-endian (z = 0 where z is empty).
fn xyz<'a>([x, y, z]: Xyz<'a>) -> impl Iterator<Item = [u8; 8]> + 'a {
    x.iter().zip(y).enumerate().flat_map(move |(i, (a, b))| [a.to_le_bytes(), b.to_le_bytes(), z_at(z, i).to_le_bytes()])
}

/// The same file with every array in one appended raw block: each array is
/// a UInt64 byte count followed by its values, little-endian, at the
/// `offset` its DataArray names (counted from the byte after the `_`).
fn vtu_binary(pos: Xyz, scalars: &[(&str, &[f64])], vectors: &[(&str, Xyz)]) -> Vec<u8> {
    let n = pos[0].len();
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
    let at = append_array(&mut data, 3 * n, xyz(pos));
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
    for (name, v) in vectors {
        let at = append_array(&mut data, 3 * v[0].len(), xyz(*v));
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
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }
    pub fn push(&mut self, t: f64, file: &str) {
        self.entries.push((t, file.to_string()));
    }
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
        for (t, f) in &self.entries {
            let _ = writeln!(s, "<DataSet timestep=\"{t}\" file=\"{f}\"/>");
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        crate::files::write_io(path, s)
    }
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

    #[test]
    fn binary_vtu_holds_every_array_exactly_as_the_ascii_one_does() {
        let (x, y) = ([0.1, -0.0, 1e-300, 3.0], [2.5, 1.0 / 3.0, -7.25e12, 0.0]);
        let p = [101325.0, -0.5, f64::MIN_POSITIVE, 1.0];
        let (vx, vy) = ([1.0, 2.0, 3.0, 4.0], [-1.0, -2.0, -3.0, 5e-324]);
        let dir = std::env::temp_dir().join(format!("cosim-vtu-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (bin, asc) = (dir.join("b.vtu"), dir.join("a.vtu"));
        write_vtu(&bin, VtkFormat::Binary, [&x, &y, &[]], &[("pressure", &p)], &[("velocity", [&vx, &vy, &[]])]).unwrap();
        write_vtu(&asc, VtkFormat::Ascii, [&x, &y, &[]], &[("pressure", &p)], &[("velocity", [&vx, &vy, &[]])]).unwrap();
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
