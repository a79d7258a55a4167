//! A solver's Advance over one long-lived stream (`AdvanceStream`).
//!
//! A unary call costs, beyond its message, a new HTTP/2 stream, request and
//! response HEADERS, trailers and three socket writes from the client (seen
//! with `strace`); the coupled loop makes two calls per step. Over a lockstep
//! stream each step is one message each way. A solver that does not serve
//! the stream (UNIMPLEMENTED) is driven with unary calls.

use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::{Code, Response, Status, Streaming};

pub struct Lockstep<Req, Resp> {
    requests: mpsc::Sender<Req>,
    answers: Streaming<Resp>,
}

impl<Req, Resp> Lockstep<Req, Resp> {
    /// Opens the stream with `open` (the client's `advance_stream`); `None`
    /// when the solver does not serve it.
    pub async fn open<F, Fut>(open: F) -> Result<Option<Self>, Status>
    where
        F: FnOnce(ReceiverStream<Req>) -> Fut,
        Fut: std::future::Future<Output = Result<Response<Streaming<Resp>>, Status>>,
    {
        let (requests, rx) = mpsc::channel(1);
        match open(ReceiverStream::new(rx)).await {
            Ok(r) => Ok(Some(Lockstep { requests, answers: r.into_inner() })),
            Err(s) if s.code() == Code::Unimplemented => Ok(None),
            Err(s) => Err(s),
        }
    }

    /// One Advance: the request out, its answer back.
    pub async fn call(&mut self, req: Req) -> Result<Response<Resp>, Status> {
        if self.requests.send(req).await.is_err() {
            return Err(Status::unavailable("the Advance stream is closed"));
        }
        match self.answers.message().await? {
            Some(r) => Ok(Response::new(r)),
            None => Err(Status::unavailable("the solver ended its Advance stream")),
        }
    }
}
