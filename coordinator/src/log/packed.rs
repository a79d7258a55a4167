//! The log's lossless compact form of the exchanged arrays
//! (`cosim.v1.PackedArrays`, specified in `proto/cosim.proto`): each double
//! field's bit patterns predicted (from the topic's last two messages, or
//! from the fields it is computed from: a position from its velocity, an
//! interface normal and segment from the positions), the residual
//! zigzag-mapped and byte-shuffled, so that the chunk compressor finds the
//! high bytes' planes nearly all zero. Decoding gives back the bytes the
//! solver sent, bit for bit.

use cosim_proto as pb;
use std::collections::BTreeMap;

/// Which fields of a topic's message are doubles, and which are computed
/// from others (so predicted from them).
pub struct Layout {
    double: fn(u32) -> bool,
    /// (position, velocity) field pairs: predictor 3.
    motion: &'static [(u32, u32)],
    /// (x, y, interface_index, normal_x, normal_y, segment_length): predictor 4.
    chord: Option<[u32; 6]>,
}

/// SolidKinematics: interface_index (8) and corner_index (12) are uint32.
pub const KINEMATICS: Layout = Layout { double: |n| !matches!(n, 8 | 12), motion: &[(1, 3), (2, 4)], chord: Some([1, 2, 8, 9, 10, 11]) };
pub const LOADS: Layout = Layout { double: |_| true, motion: &[], chord: None };

/// The two last bit patterns of each field of one topic, and (packing) the
/// last message's log time, for prediction.
#[derive(Default)]
pub struct History {
    fields: BTreeMap<u32, [Vec<u64>; 2]>,
    time_ns: Option<u64>,
}

impl History {
    /// The most a field of `n` values can be predicted from its own history.
    fn own_predictor(&self, number: u32, n: usize) -> u32 {
        match self.fields.get(&number) {
            Some([p1, p2]) if p1.len() == n && p2.len() == n => 2,
            Some([p1, _]) if p1.len() == n => 1,
            _ => 0,
        }
    }

    fn last(&self, number: u32, n: usize) -> Option<&[u64]> {
        self.fields.get(&number).map(|[p1, _]| &p1[..]).filter(|p| p.len() == n)
    }

    fn push(&mut self, number: u32, bits: Vec<u64>) {
        let e = self.fields.entry(number).or_default();
        e[1] = std::mem::replace(&mut e[0], bits);
    }
}

fn zigzag(d: u64) -> u64 {
    (d << 1) ^ (((d as i64) >> 63) as u64)
}

fn unzigzag(z: u64) -> u64 {
    (z >> 1) ^ (z & 1).wrapping_neg()
}

fn f(bits: u64) -> f64 {
    f64::from_bits(bits)
}

/// The predictions of a field of `n` values under `predictor`, from its
/// history and the message's fields decoded so far (`this`); None when they
/// are not at hand.
fn predictions(layout: &Layout, number: u32, n: usize, predictor: u32, dt: f64, h: &History, this: &BTreeMap<u32, Vec<u64>>) -> Option<Vec<u64>> {
    match predictor {
        0 => Some(vec![0; n]),
        1 => h.last(number, n).map(<[u64]>::to_vec),
        2 => match h.fields.get(&number) {
            Some([p1, p2]) if p1.len() == n && p2.len() == n => Some(p1.iter().zip(p2).map(|(a, b)| a.wrapping_mul(2).wrapping_sub(*b)).collect()),
            _ => None,
        },
        // The trapezoidal rule: x_{n-1} + (dt / 2) (v_n + v_{n-1}).
        3 => {
            let &(_, vel) = layout.motion.iter().find(|(p, _)| *p == number)?;
            let (x1, v1, v) = (h.last(number, n)?, h.last(vel, n)?, this.get(&vel).filter(|v| v.len() == n)?);
            Some((0..n).map(|k| (f(x1[k]) + (dt * 0.5) * (f(v[k]) + f(v1[k]))).to_bits()).collect())
        }
        // Eq. 23's chord rule along the interface list (see the proto). The
        // log format's own rule, not a call into the solid's interface.rs: a
        // log must decode alike after the solid changes, or from another solid.
        4 => {
            let [fx, fy, fi, nx, ny, ds] = layout.chord?;
            let (x, y, idx) = (this.get(&fx)?, this.get(&fy)?, this.get(&fi)?);
            if idx.len() != n || ![nx, ny, ds].contains(&number) || x.len() != y.len() || idx.iter().any(|&i| i as usize >= x.len()) {
                return None;
            }
            let at = |j: usize| (f(x[idx[j] as usize]), f(y[idx[j] as usize]));
            let norm = |dx: f64, dy: f64| (dx * dx + dy * dy).sqrt();
            Some(
                (0..n)
                    .map(|j| {
                        let c = at(j);
                        let (p, q) = match (j.checked_sub(1).map(at), (j + 1 < n).then(|| at(j + 1))) {
                            (Some(p), Some(q)) => (p, q),
                            (Some(p), None) => (p, (c.0 + (c.0 - p.0), c.1 + (c.1 - p.1))),
                            (None, Some(q)) => ((c.0 - (q.0 - c.0), c.1 - (q.1 - c.1)), q),
                            (None, None) => (c, c),
                        };
                        let (tx, ty) = (q.0 - p.0, q.1 - p.1);
                        let len = norm(tx, ty);
                        let v = if number == ds {
                            0.5 * norm(c.0 - p.0, c.1 - p.1) + 0.5 * norm(q.0 - c.0, q.1 - c.1)
                        } else if !(len > 0.0) {
                            0.0
                        } else if number == nx {
                            ty / len
                        } else {
                            -tx / len
                        };
                        v.to_bits()
                    })
                    .collect(),
            )
        }
        _ => None,
    }
}

/// When a predictor can be decoded: its inputs decoded before it.
fn stage(predictor: u32) -> u8 {
    match predictor {
        3 => 1,
        4 => 2,
        _ => 0,
    }
}

/// The length-delimited fields of a message in the order sent, or None if
/// it holds anything else or a field twice (then it is logged whole).
fn fields(mut b: &[u8]) -> Option<Vec<(u32, &[u8])>> {
    let mut out = Vec::new();
    while !b.is_empty() {
        let key = prost::encoding::decode_varint(&mut b).ok()?;
        if key & 7 != 2 || key >> 3 > u32::MAX as u64 {
            return None;
        }
        let len = prost::encoding::decode_varint(&mut b).ok()? as usize;
        if len > b.len() {
            return None;
        }
        let number = (key >> 3) as u32;
        if out.iter().any(|&(n, _)| n == number) {
            return None;
        }
        out.push((number, &b[..len]));
        b = &b[len..];
    }
    Some(out)
}

/// A field's values as predictors read them: a double field's bit patterns,
/// a packed varint field's values (None if it is not one).
fn values(layout: &Layout, number: u32, payload: &[u8]) -> Option<Vec<u64>> {
    if (layout.double)(number) {
        return payload.len().is_multiple_of(8).then(|| payload.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes"))).collect());
    }
    let mut b = payload;
    let mut out = Vec::new();
    while !b.is_empty() {
        out.push(prost::encoding::decode_varint(&mut b).ok()?);
    }
    Some(out)
}

/// Bits the residuals take before the compressor: the encoder's choice.
fn cost(bits: &[u64], pred: &[u64]) -> u64 {
    bits.iter().zip(pred).map(|(r, p)| 64 - zigzag(r.wrapping_sub(*p)).leading_zeros() as u64).sum()
}

/// Packs one message of a topic laid out as `layout`, logged at `time_ns`;
/// `h` is the topic's history, updated.
pub fn pack(msg: &[u8], time_ns: u64, layout: &Layout, h: &mut History) -> pb::PackedArrays {
    let Some(fields) = fields(msg) else { return pb::PackedArrays { raw: msg.to_vec(), ..Default::default() } };
    let dt = h.time_ns.map_or(0.0, |t0| time_ns.saturating_sub(t0) as f64 * 1e-9);
    let this: BTreeMap<u32, Vec<u64>> = fields.iter().filter_map(|&(number, p)| Some((number, values(layout, number, p)?))).collect();
    let mut out = Vec::with_capacity(fields.len());
    for (number, payload) in fields {
        let Some(bits) = this.get(&number).filter(|_| (layout.double)(number)) else {
            out.push(pb::PackedField { number, width: 1, predictor: 0, planes: payload.to_vec() });
            continue;
        };
        let n = bits.len();
        let mut best = (h.own_predictor(number, n), u64::MAX, Vec::new());
        for predictor in [best.0, 3, 4] {
            if let Some(pred) = predictions(layout, number, n, predictor, dt, h, &this) {
                let c = cost(bits, &pred);
                if c < best.1 {
                    best = (predictor, c, pred);
                }
            }
        }
        let (predictor, _, pred) = best;
        let mut planes = vec![0u8; payload.len()];
        for (k, (&r, &p)) in bits.iter().zip(&pred).enumerate() {
            for (byte, v) in zigzag(r.wrapping_sub(p)).to_le_bytes().into_iter().enumerate() {
                planes[byte * n + k] = v;
            }
        }
        out.push(pb::PackedField { number, width: 8, predictor, planes });
    }
    for (number, bits) in this {
        if (layout.double)(number) {
            h.push(number, bits);
        }
    }
    h.time_ns = Some(time_ns);
    pb::PackedArrays { fields: out, raw: Vec::new(), dt }
}

/// The message bytes a PackedArrays stands for (its `dt` says what `pack`
/// took from the log times); `h` is the topic's history, updated as `pack`
/// updated it.
pub fn unpack(p: &pb::PackedArrays, layout: &Layout, h: &mut History) -> Result<Vec<u8>, String> {
    if p.fields.is_empty() {
        return Ok(p.raw.clone());
    }
    // Each field's values, decoded in the order their predictors need.
    let mut this = BTreeMap::new();
    for s in 0..3 {
        for f in p.fields.iter().filter(|f| stage(f.predictor) == s) {
            let bits = match f.width {
                1 => match values(layout, f.number, &f.planes) {
                    Some(v) => v,
                    None => continue,
                },
                8 if f.planes.len().is_multiple_of(8) => {
                    let n = f.planes.len() / 8;
                    let pred = predictions(layout, f.number, n, f.predictor, p.dt, h, &this)
                        .ok_or_else(|| format!("field {}: predictor {} needs data the log does not have (a message missing before it?)", f.number, f.predictor))?;
                    (0..n).map(|k| unzigzag(u64::from_le_bytes(std::array::from_fn(|byte| f.planes[byte * n + k]))).wrapping_add(pred[k])).collect()
                }
                w => return Err(format!("field {}: width {w} with {} bytes", f.number, f.planes.len())),
            };
            this.insert(f.number, bits);
        }
    }
    let mut out = Vec::with_capacity(p.fields.iter().map(|f| f.planes.len() + 8).sum());
    for f in &p.fields {
        prost::encoding::encode_key(f.number, prost::encoding::WireType::LengthDelimited, &mut out);
        prost::encoding::encode_varint(f.planes.len() as u64, &mut out);
        if f.width == 1 {
            out.extend_from_slice(&f.planes);
        } else {
            out.extend(this[&f.number].iter().flat_map(|r| r.to_le_bytes()));
        }
    }
    for f in p.fields.iter().filter(|f| f.width == 8) {
        h.push(f.number, this.remove(&f.number).expect("decoded above"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost::Message;

    fn round_trip(msg: &[u8], t: u64, layout: &Layout, he: &mut History, hd: &mut History) -> pb::PackedArrays {
        let p = pack(msg, t, layout, he);
        let back = unpack(&pb::PackedArrays::decode(p.encode_to_vec().as_slice()).unwrap(), layout, hd).unwrap();
        assert_eq!(back, msg);
        p
    }

    fn predictor(p: &pb::PackedArrays, number: u32) -> u32 {
        p.fields.iter().find(|f| f.number == number).unwrap().predictor
    }

    /// A run of kinematics messages packs and unpacks to the same bytes,
    /// through every predictor, a length change and NaN/inf/-0 values.
    #[test]
    fn round_trip_is_bit_exact() {
        let (mut he, mut hd) = (History::default(), History::default());
        for step in 0..7u32 {
            let n = if step == 4 { 3 } else { 5 };
            let f = |k: usize, s: f64| (0..n).map(|i| (i as f64 + 1.0) * s + k as f64 * 1e-7 * step as f64).collect::<Vec<f64>>();
            let mut k = pb::SolidKinematics {
                x: f(0, 0.1),
                y: f(1, -0.2),
                vx: f(2, 1e-3),
                vy: f(3, -1e-3),
                volume: f(4, 1e-5),
                interface_index: vec![0, 1, 2],
                normal_x: vec![0.0, -0.0, 1.0],
                normal_y: vec![f64::NAN, f64::INFINITY, -1.0],
                segment_length: vec![1e-300, 5e-324, 0.0025],
                ..Default::default()
            };
            k.ax = vec![f64::MIN_POSITIVE; n];
            let p = round_trip(&k.encode_to_vec(), 1000 * step as u64, &KINEMATICS, &mut he, &mut hd);
            assert!(predictor(&p, 3) <= [0, 1, 2, 2, 0, 0, 1][step as usize], "step {step}");
            assert_eq!(p.fields.iter().find(|f| f.number == 8).unwrap().width, 1);
        }
    }

    /// A body moving at constant speed along its face: its positions are
    /// predicted from its velocities, its normals and segments from its
    /// positions, and all of them leave residuals of a few bits at most.
    #[test]
    fn positions_and_interface_geometry_come_from_what_they_are_computed_from() {
        let (mut he, mut hd) = (History::default(), History::default());
        let (n, dt) = (40usize, 1e-4);
        let mut last = None;
        // A circular arc of particles moving as a rigid body, its speed
        // changing unevenly from step to step (so predictor 2 misses) and its
        // positions integrated by the trapezoidal rule.
        let mut x: Vec<f64> = (0..n).map(|i| 0.1 * (i as f64 * 0.05).cos()).collect();
        let mut y: Vec<f64> = (0..n).map(|i| 0.1 * (i as f64 * 0.05).sin()).collect();
        let mut v = (0.3, -0.2);
        for step in 0..4u64 {
            let t = step as f64 * dt;
            if step > 0 {
                let v1 = v;
                v = (0.3 + 1e-2 * (step as f64).powi(3), -0.2);
                for k in 0..n {
                    x[k] += dt * 0.5 * (v.0 + v1.0);
                    y[k] += dt * 0.5 * (v.1 + v1.1);
                }
            }
            let (x, y) = (x.clone(), y.clone());
            let idx: Vec<u32> = (0..n as u32).collect();
            let at = |j: usize| (x[j], y[j]);
            let (mut nx, mut ny, mut ds) = (vec![], vec![], vec![]);
            for j in 0..n {
                let c = at(j);
                let p = if j > 0 { at(j - 1) } else { (c.0 - (at(1).0 - c.0), c.1 - (at(1).1 - c.1)) };
                let q = if j + 1 < n { at(j + 1) } else { (c.0 + (c.0 - p.0), c.1 + (c.1 - p.1)) };
                let (tx, ty) = (q.0 - p.0, q.1 - p.1);
                let len = (tx * tx + ty * ty).sqrt();
                nx.push(ty / len);
                ny.push(-tx / len);
                ds.push(0.5 * ((c.0 - p.0).powi(2) + (c.1 - p.1).powi(2)).sqrt() + 0.5 * ((q.0 - c.0).powi(2) + (q.1 - c.1).powi(2)).sqrt());
            }
            let k = pb::SolidKinematics { x, y, vx: vec![v.0; n], vy: vec![v.1; n], volume: vec![1e-5; n], interface_index: idx, normal_x: nx, normal_y: ny, segment_length: ds, ..Default::default() };
            last = Some(round_trip(&k.encode_to_vec(), (t * 1e9).round() as u64, &KINEMATICS, &mut he, &mut hd));
            let p = last.as_ref().unwrap();
            for number in [9, 10, 11] {
                assert_eq!(predictor(p, number), 4, "step {step}, field {number}");
                let planes = &p.fields.iter().find(|f| f.number == number).unwrap().planes;
                assert!(planes.iter().all(|&b| b == 0), "step {step}, field {number}: the chord rule is the solid's, residual 0");
            }
            if step >= 1 {
                assert_eq!(predictor(p, 1), 3, "step {step}: x from vx");
            }
        }
        // x residuals: rounding (x += ... is not x + ...) and the log times'
        // ns rounding of dt, under 2^16 ulps.
        let planes = &last.unwrap().fields[0].planes;
        assert!(planes[2 * n..].iter().all(|&b| b == 0), "bytes 2-7 of every x residual are zero");
    }

    /// Bytes that are not length-delimited fields, or hold a field twice, are kept whole.
    #[test]
    fn other_messages_are_kept_raw() {
        let stats = pb::StepStats { substeps: 3, v_max: 1.5, ..Default::default() }.encode_to_vec();
        let p = pack(&stats, 0, &LOADS, &mut History::default());
        assert!(p.fields.is_empty());
        assert_eq!(unpack(&p, &LOADS, &mut History::default()).unwrap(), stats);
        let mut twice = pb::FluidLoads { pressure: vec![1.0], ..Default::default() }.encode_to_vec();
        twice.extend(twice.clone());
        let p = pack(&twice, 0, &LOADS, &mut History::default());
        assert_eq!(p.raw, twice);
    }

    /// A slowly varying field's high planes come out zero.
    #[test]
    fn smooth_fields_leave_high_planes_zero() {
        let mut h = History::default();
        let mut last = None;
        for s in 0..3 {
            let l = pb::FluidLoads { pressure: (0..100).map(|i| 1000.0 + i as f64 + s as f64 * 1e-6).collect(), ..Default::default() };
            last = Some(pack(&l.encode_to_vec(), s, &LOADS, &mut h));
        }
        let planes = &last.unwrap().fields[0].planes;
        assert!(planes[400..].iter().all(|&b| b == 0), "bytes 4-7 of every residual are zero");
    }
}
