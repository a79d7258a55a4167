//! The exchange as the coordinator forwards it: what one solver answers goes
//! on to the other solver and to the log as the bytes it arrived in, not
//! decoded and encoded again (tens of kB per step at the paper's spacings).
//!
//! The messages below are wire twins of the contract's Advance messages, with
//! the forwarded field as `bytes`: an embedded message and a bytes field are
//! both length-delimited, so each twin reads and writes exactly what the
//! contract's message does. A solver sees the contract's messages.

use bytes::Bytes;
use cosim_proto::{ProbeValues, StepStats};
use http::uri::PathAndQuery;
use tonic::client::Grpc;
use tonic::transport::Channel;
use tonic::{Request, Response, Status, Streaming};
use tonic_prost::ProstCodec;

/// `cosim.v1.FluidAdvanceRequest`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FluidAdvanceRequest {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(double, tag = "2")]
    pub dt: f64,
    /// `cosim.v1.SolidKinematics`, encoded.
    #[prost(bytes = "bytes", optional, tag = "3")]
    pub solid: Option<Bytes>,
    #[prost(bool, tag = "4")]
    pub probes: bool,
}

/// `cosim.v1.FluidAdvanceResponse`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FluidAdvanceResponse {
    /// `cosim.v1.FluidLoads`, encoded.
    #[prost(bytes = "bytes", optional, tag = "1")]
    pub loads: Option<Bytes>,
    #[prost(double, tag = "2")]
    pub stable_dt: f64,
    #[prost(message, optional, tag = "3")]
    pub stats: Option<StepStats>,
    #[prost(message, optional, tag = "4")]
    pub probes: Option<ProbeValues>,
}

/// `cosim.v1.SolidAdvanceRequest`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct SolidAdvanceRequest {
    #[prost(double, tag = "1")]
    pub t: f64,
    #[prost(double, tag = "2")]
    pub dt: f64,
    /// `cosim.v1.FluidLoads`, encoded.
    #[prost(bytes = "bytes", optional, tag = "3")]
    pub loads: Option<Bytes>,
    #[prost(bool, tag = "4")]
    pub probes: bool,
}

/// `cosim.v1.SolidAdvanceResponse`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct SolidAdvanceResponse {
    /// `cosim.v1.SolidKinematics`, encoded.
    #[prost(bytes = "bytes", optional, tag = "1")]
    pub kinematics: Option<Bytes>,
    #[prost(double, tag = "2")]
    pub stable_dt: f64,
    #[prost(message, optional, tag = "3")]
    pub stats: Option<StepStats>,
    #[prost(message, optional, tag = "4")]
    pub probes: Option<ProbeValues>,
}

/// A solver's Advance and AdvanceStream, called with the wire twins.
pub struct AdvanceClient {
    inner: Grpc<Channel>,
    unary: &'static str,
    stream: &'static str,
}

impl AdvanceClient {
    pub fn fluid(channel: Channel) -> Self {
        Self::new(channel, "/cosim.v1.FluidSolver/Advance", "/cosim.v1.FluidSolver/AdvanceStream")
    }

    pub fn solid(channel: Channel) -> Self {
        Self::new(channel, "/cosim.v1.SolidSolver/Advance", "/cosim.v1.SolidSolver/AdvanceStream")
    }

    fn new(channel: Channel, unary: &'static str, stream: &'static str) -> Self {
        let inner = Grpc::new(channel).max_decoding_message_size(cosim_proto::MAX_MESSAGE_BYTES).max_encoding_message_size(cosim_proto::MAX_MESSAGE_BYTES);
        AdvanceClient { inner, unary, stream }
    }

    async fn ready(&mut self) -> Result<(), Status> {
        self.inner.ready().await.map_err(|e| Status::unavailable(format!("connection not ready: {e}")))
    }

    /// One unary Advance.
    pub async fn advance<Req, Resp>(&mut self, req: Req) -> Result<Response<Resp>, Status>
    where
        Req: prost::Message + Send + Sync + 'static,
        Resp: prost::Message + Default + Send + Sync + 'static,
    {
        self.ready().await?;
        self.inner.unary(Request::new(req), PathAndQuery::from_static(self.unary), ProstCodec::default()).await
    }

    /// Opens AdvanceStream with `requests` as the outbound messages.
    pub async fn advance_stream<S, Req, Resp>(&mut self, requests: S) -> Result<Response<Streaming<Resp>>, Status>
    where
        S: tokio_stream::Stream<Item = Req> + Send + 'static,
        Req: prost::Message + Send + Sync + 'static,
        Resp: prost::Message + Default + Send + Sync + 'static,
    {
        self.ready().await?;
        self.inner.streaming(Request::new(requests), PathAndQuery::from_static(self.stream), ProstCodec::default()).await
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
        pb::FluidLoads { pressure: vec![1.0, 2.0], force_x: vec![3.0, 4.0], force_y: vec![5.0, 6.0] }
    }

    fn stats() -> pb::StepStats {
        pb::StepStats { substeps: 3, compute_seconds: 0.25, ..Default::default() }
    }

    /// Each twin writes the bytes its contract message writes, and reads them back.
    #[test]
    fn twins_read_and_write_what_the_contract_messages_do() {
        let probes = Some(pb::ProbeValues { values: vec![7.0, -8.5] });
        let k = Bytes::from(kinematics().encode_to_vec());
        let l = Bytes::from(loads().encode_to_vec());

        let c = pb::FluidAdvanceRequest { t: 0.5, dt: 1e-4, solid: Some(kinematics()), probes: true };
        let w = FluidAdvanceRequest { t: 0.5, dt: 1e-4, solid: Some(k.clone()), probes: true };
        assert_eq!(c.encode_to_vec(), w.encode_to_vec());
        assert_eq!(FluidAdvanceRequest::decode(&c.encode_to_vec()[..]).unwrap(), w);

        let c = pb::FluidAdvanceResponse { loads: Some(loads()), stable_dt: 2e-5, stats: Some(stats()), probes: probes.clone() };
        let w = FluidAdvanceResponse { loads: Some(l.clone()), stable_dt: 2e-5, stats: Some(stats()), probes: probes.clone() };
        assert_eq!(c.encode_to_vec(), w.encode_to_vec());
        assert_eq!(FluidAdvanceResponse::decode(&c.encode_to_vec()[..]).unwrap(), w);

        let c = pb::SolidAdvanceRequest { t: 0.5, dt: 1e-4, loads: Some(loads()), probes: true };
        let w = SolidAdvanceRequest { t: 0.5, dt: 1e-4, loads: Some(l), probes: true };
        assert_eq!(c.encode_to_vec(), w.encode_to_vec());
        assert_eq!(SolidAdvanceRequest::decode(&c.encode_to_vec()[..]).unwrap(), w);

        let c = pb::SolidAdvanceResponse { kinematics: Some(kinematics()), stable_dt: 3e-6, stats: Some(stats()), probes: probes.clone() };
        let w = SolidAdvanceResponse { kinematics: Some(k), stable_dt: 3e-6, stats: Some(stats()), probes };
        assert_eq!(c.encode_to_vec(), w.encode_to_vec());
        assert_eq!(SolidAdvanceResponse::decode(&c.encode_to_vec()[..]).unwrap(), w);

        // A solver that does not know `probes` answers without them: the twin reads None.
        let c = pb::FluidAdvanceResponse { loads: Some(loads()), stable_dt: 2e-5, stats: Some(stats()), probes: None };
        assert_eq!(FluidAdvanceResponse::decode(&c.encode_to_vec()[..]).unwrap().probes, None);
    }
}
