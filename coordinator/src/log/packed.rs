//! The log's lossless compact form of the exchanged arrays
//! (`cosim.v1.PackedArrays`, specified in `proto/cosim.proto`): each double
//! field's bit patterns predicted from the topic's last two messages, the
//! residual zigzag-mapped and byte-shuffled, so that the chunk compressor
//! finds the high bytes' planes nearly all zero. Decoding gives back the
//! bytes the solver sent, bit for bit.

use cosim_proto as pb;
use std::collections::BTreeMap;

/// The two last bit patterns of each field of one topic, for prediction.
#[derive(Default)]
pub struct History {
    fields: BTreeMap<u32, [Vec<u64>; 2]>,
}

impl History {
    /// The predictor for a field of `n` values (the most its history allows),
    /// and the prediction of value k.
    fn predictor(&self, number: u32, n: usize) -> u32 {
        match self.fields.get(&number) {
            Some([p1, p2]) if p1.len() == n && p2.len() == n => 2,
            Some([p1, _]) if p1.len() == n => 1,
            _ => 0,
        }
    }

    fn predict(&self, number: u32, predictor: u32, k: usize) -> u64 {
        match (predictor, self.fields.get(&number)) {
            (1, Some([p1, _])) => p1[k],
            (2, Some([p1, p2])) => p1[k].wrapping_mul(2).wrapping_sub(p2[k]),
            _ => 0,
        }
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

/// The length-delimited fields of a message in the order sent, or None if
/// it holds anything else (then it is logged whole).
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
        out.push(((key >> 3) as u32, &b[..len]));
        b = &b[len..];
    }
    Some(out)
}

/// Packs one message of a topic whose double fields are those `is_double`
/// names; `h` is the topic's history, updated.
pub fn pack(msg: &[u8], is_double: impl Fn(u32) -> bool, h: &mut History) -> pb::PackedArrays {
    let Some(fields) = fields(msg) else { return pb::PackedArrays { fields: Vec::new(), raw: msg.to_vec() } };
    let mut out = Vec::with_capacity(fields.len());
    for (number, payload) in fields {
        if !is_double(number) || !payload.len().is_multiple_of(8) {
            out.push(pb::PackedField { number, width: 1, predictor: 0, planes: payload.to_vec() });
            continue;
        }
        let n = payload.len() / 8;
        let bits: Vec<u64> = payload.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes"))).collect();
        let predictor = h.predictor(number, n);
        let mut planes = vec![0u8; payload.len()];
        for (k, &r) in bits.iter().enumerate() {
            let z = zigzag(r.wrapping_sub(h.predict(number, predictor, k)));
            for (byte, v) in z.to_le_bytes().into_iter().enumerate() {
                planes[byte * n + k] = v;
            }
        }
        h.push(number, bits);
        out.push(pb::PackedField { number, width: 8, predictor, planes });
    }
    pb::PackedArrays { fields: out, raw: Vec::new() }
}

/// The message bytes a PackedArrays stands for; `h` is the topic's history,
/// updated as `pack` updated it.
pub fn unpack(p: &pb::PackedArrays, h: &mut History) -> Result<Vec<u8>, String> {
    if p.fields.is_empty() {
        return Ok(p.raw.clone());
    }
    let mut out = Vec::with_capacity(p.fields.iter().map(|f| f.planes.len() + 8).sum());
    for f in &p.fields {
        prost::encoding::encode_key(f.number, prost::encoding::WireType::LengthDelimited, &mut out);
        prost::encoding::encode_varint(f.planes.len() as u64, &mut out);
        match f.width {
            1 => out.extend_from_slice(&f.planes),
            8 if f.planes.len().is_multiple_of(8) => {
                let n = f.planes.len() / 8;
                let expected = h.predictor(f.number, n);
                if f.predictor > expected {
                    return Err(format!("field {}: predictor {} needs history the log does not have (a message missing before it?)", f.number, f.predictor));
                }
                let mut bits = Vec::with_capacity(n);
                for k in 0..n {
                    let z = u64::from_le_bytes(std::array::from_fn(|byte| f.planes[byte * n + k]));
                    let r = unzigzag(z).wrapping_add(h.predict(f.number, f.predictor, k));
                    out.extend_from_slice(&r.to_le_bytes());
                    bits.push(r);
                }
                h.push(f.number, bits);
            }
            w => return Err(format!("field {}: width {w} with {} bytes", f.number, f.planes.len())),
        }
    }
    Ok(out)
}

/// The double fields of the two exchanged messages.
pub fn kinematics_double(number: u32) -> bool {
    // SolidKinematics: interface_index (8) and corner_index (12) are uint32.
    !matches!(number, 8 | 12)
}

pub fn loads_double(_: u32) -> bool {
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost::Message;

    /// A run of kinematics messages packs and unpacks to the same bytes,
    /// through all three predictors, a length change and NaN/inf/-0 values.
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
            let bytes = k.encode_to_vec();
            let p = pack(&bytes, kinematics_double, &mut he);
            let expect_pred = [0, 1, 2, 2, 0, 0, 1][step as usize];
            assert_eq!(p.fields[0].predictor, expect_pred, "step {step}");
            assert_eq!(p.fields.iter().find(|f| f.number == 8).unwrap().width, 1);
            let back = unpack(&pb::PackedArrays::decode(p.encode_to_vec().as_slice()).unwrap(), &mut hd).unwrap();
            assert_eq!(back, bytes, "step {step}");
        }
    }

    /// Bytes that are not length-delimited fields are kept whole.
    #[test]
    fn other_messages_are_kept_raw() {
        let stats = pb::StepStats { substeps: 3, v_max: 1.5, ..Default::default() }.encode_to_vec();
        let p = pack(&stats, loads_double, &mut History::default());
        assert!(p.fields.is_empty());
        assert_eq!(unpack(&p, &mut History::default()).unwrap(), stats);
    }

    /// A slowly varying field's high planes come out zero.
    #[test]
    fn smooth_fields_leave_high_planes_zero() {
        let mut h = History::default();
        let mut last = None;
        for s in 0..3 {
            let l = pb::FluidLoads { pressure: (0..100).map(|i| 1000.0 + i as f64 + s as f64 * 1e-6).collect(), ..Default::default() };
            last = Some(pack(&l.encode_to_vec(), loads_double, &mut h));
        }
        let planes = &last.unwrap().fields[0].planes;
        assert!(planes[400..].iter().all(|&b| b == 0), "bytes 4-7 of every residual are zero");
    }
}
