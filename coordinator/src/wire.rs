//! The exchange as the coordinator forwards it: what one solver answers goes
//! on to the other solver and to the log as the bytes it arrived in, not
//! decoded and encoded again (tens of kB per step at the paper's spacings).
//!
//! The messages below are wire twins of the contract's Advance messages, with
//! the forwarded field as `bytes`: an embedded message and a bytes field are
//! both length-delimited, so each twin reads and writes exactly what the
//! contract's message does. A solver sees the contract's messages.

use bytes::Bytes;
use cosim_proto::StepStats;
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
