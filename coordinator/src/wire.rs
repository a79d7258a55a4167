//! The exchange as the coordinator forwards it: what one solver answers goes
//! on to the other solver and to the log as the bytes it arrived in, not
//! decoded and encoded again (tens of kB per step at the paper's spacings).
//!
//! The messages below are wire twins of the contract's Advance messages, with
//! the forwarded field as `bytes` (one twin for the fluid's and the solid's
//! alike, whose layouts are the same): an embedded message and a bytes field are
//! both length-delimited, so each twin reads and writes exactly what the
//! contract's message does. A solver sees the contract's messages.

use bytes::Bytes;
use cosim_proto::{ProbeValues, StepStats};

/// `cosim.v1.FluidAdvanceRequest` and `cosim.v1.SolidAdvanceRequest`: the
/// two share their layout, field 3 being what the partner sent.
#[derive(Clone, PartialEq, prost::Message)]
pub struct AdvanceRequest {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(double, tag = "2")]
    pub dt: f64,
    /// `solid` (`cosim.v1.SolidKinematics`) to the fluid, `loads`
    /// (`cosim.v1.FluidLoads`) to the solid, encoded.
    #[prost(bytes = "bytes", optional, tag = "3")]
    pub partner: Option<Bytes>,
    #[prost(bool, tag = "4")]
    pub probes: bool,
    /// `cosim.v1.Take`: 0 (final) in the explicit schemes, so their requests
    /// carry no field 5.
    #[prost(enumeration = "cosim_proto::Take", tag = "5")]
    pub take: i32,
}

/// `cosim.v1.FluidAdvanceResponse` and `cosim.v1.SolidAdvanceResponse`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct AdvanceAnswer {
    /// `loads` (`cosim.v1.FluidLoads`) from the fluid, `kinematics`
    /// (`cosim.v1.SolidKinematics`) from the solid, encoded.
    #[prost(bytes = "bytes", optional, tag = "1")]
    pub partner: Option<Bytes>,
    #[prost(double, tag = "2")]
    pub stable_dt: f64,
    #[prost(message, optional, tag = "3")]
    pub stats: Option<StepStats>,
    #[prost(message, optional, tag = "4")]
    pub probes: Option<ProbeValues>,
}

/// What a solver sent for its partner, checked before it is forwarded (the
/// contract's lengths and finiteness, and `n` coupling particles), so that a
/// bad answer is blamed on its sender, not on the partner that refuses it.
pub fn check_partner_data(kinematics: bool, data: &[u8], n: usize) -> Result<(), String> {
    use prost::Message;
    if kinematics {
        let k = cosim_proto::SolidKinematics::decode(data).map_err(|e| format!("SolidKinematics does not decode: {e}"))?;
        k.validate()?;
        if k.len() != n {
            return Err(format!("SolidKinematics has {} coupling particles, Configure answered {n}", k.len()));
        }
        Ok(())
    } else {
        let l = cosim_proto::FluidLoads::decode(data).map_err(|e| format!("FluidLoads does not decode: {e}"))?;
        l.validate(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cosim_proto as pb;
    use prost::Message;

    fn kinematics() -> pb::SolidKinematics {
        pb::SolidKinematics { x: vec![0.1, 0.2], y: vec![0.3, 0.4], ..Default::default() }
    }

    fn loads() -> pb::FluidLoads {
        pb::FluidLoads { pressure: vec![1.0, 2.0], force_x: vec![3.0, 4.0], force_y: vec![5.0, 6.0], ..Default::default() }
    }

    fn stats() -> pb::StepStats {
        pb::StepStats { substeps: 3, compute_seconds: 0.25, ..Default::default() }
    }

    #[test]
    fn partner_data_is_checked_for_length_and_finiteness() {
        let k = pb::SolidKinematics { x: vec![0.1, 0.2], y: vec![0.3, 0.4], vx: vec![0.0; 2], vy: vec![0.0; 2], volume: vec![1e-4; 2], ..Default::default() };
        assert_eq!(check_partner_data(true, &k.encode_to_vec(), 2), Ok(()));
        assert!(check_partner_data(true, &k.encode_to_vec(), 3).unwrap_err().contains("2 coupling particles"));
        let mut bad = k.clone();
        bad.vy[1] = f64::NAN;
        assert!(check_partner_data(true, &bad.encode_to_vec(), 2).is_err());
        assert_eq!(check_partner_data(false, &loads().encode_to_vec(), 2), Ok(()));
        assert!(check_partner_data(false, &loads().encode_to_vec(), 3).unwrap_err().contains("expected 3"));
    }

    /// Each twin writes the bytes its contract messages write, and reads them back.
    #[test]
    fn twins_read_and_write_what_the_contract_messages_do() {
        let probes = Some(pb::ProbeValues { values: vec![7.0, -8.5] });
        let k = Bytes::from(kinematics().encode_to_vec());
        let l = Bytes::from(loads().encode_to_vec());
        let twin = |partner: &Bytes| AdvanceRequest { t: 0.5, dt: 1e-4, partner: Some(partner.clone()), probes: true, take: pb::Take::Retake as i32 };
        let answer = |partner: &Bytes, stable_dt| AdvanceAnswer { partner: Some(partner.clone()), stable_dt, stats: Some(stats()), probes: probes.clone() };

        let c = pb::FluidAdvanceRequest { t: 0.5, dt: 1e-4, solid: Some(kinematics()), probes: true, take: pb::Take::Retake as i32 };
        assert_eq!(c.encode_to_vec(), twin(&k).encode_to_vec());
        assert_eq!(AdvanceRequest::decode(&c.encode_to_vec()[..]).unwrap(), twin(&k));
        let c = pb::SolidAdvanceRequest { t: 0.5, dt: 1e-4, loads: Some(loads()), probes: true, take: pb::Take::Retake as i32 };
        assert_eq!(c.encode_to_vec(), twin(&l).encode_to_vec());
        assert_eq!(AdvanceRequest::decode(&c.encode_to_vec()[..]).unwrap(), twin(&l));

        let c = pb::FluidAdvanceResponse { loads: Some(loads()), stable_dt: 2e-5, stats: Some(stats()), probes: probes.clone() };
        assert_eq!(c.encode_to_vec(), answer(&l, 2e-5).encode_to_vec());
        assert_eq!(AdvanceAnswer::decode(&c.encode_to_vec()[..]).unwrap(), answer(&l, 2e-5));
        let c = pb::SolidAdvanceResponse { kinematics: Some(kinematics()), stable_dt: 3e-6, stats: Some(stats()), probes: probes.clone() };
        assert_eq!(c.encode_to_vec(), answer(&k, 3e-6).encode_to_vec());
        assert_eq!(AdvanceAnswer::decode(&c.encode_to_vec()[..]).unwrap(), answer(&k, 3e-6));

        // A solver that does not know `probes` answers without them: the twin reads None.
        let c = pb::FluidAdvanceResponse { loads: Some(loads()), stable_dt: 2e-5, stats: Some(stats()), probes: None };
        assert_eq!(AdvanceAnswer::decode(&c.encode_to_vec()[..]).unwrap().probes, None);
    }
}
