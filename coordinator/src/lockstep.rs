//! A solver's Advance over one long-lived stream (`AdvanceStream`).
//!
//! A unary call costs, beyond its message, a new HTTP/2 stream, request and
//! response HEADERS, trailers and three socket writes from the client (seen
//! with `strace`); the coupled loop makes two calls per step. Over a lockstep
//! stream each step is one message each way. A solver that does not serve
//! the stream (UNIMPLEMENTED) is driven with unary calls.
//!
//! The stream is opened with its first request already sent: a server may
//! send its response headers only with its first answer (Python's grpc
//! does), so waiting for them before sending would wait for ever.

use std::future::Future;
use std::pin::Pin;
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::{Code, Response, Status, Streaming};

type Opening<Resp> = Pin<Box<dyn Future<Output = Result<Response<Streaming<Resp>>, Status>> + Send>>;

enum Answers<Resp> {
    /// The call is made; its headers come with (or before) the first answer.
    Opening(Opening<Resp>),
    Open(Streaming<Resp>),
}

pub struct Lockstep<Req, Resp> {
    requests: mpsc::Sender<Req>,
    answers: Answers<Resp>,
}

/// What a call over the stream gave.
pub enum Called<Resp> {
    Answer(Response<Resp>),
    /// The solver does not serve the stream (its first answer was
    /// UNIMPLEMENTED): drive it with unary calls, this request included.
    Unimplemented,
}

impl<Req, Resp> Lockstep<Req, Resp> {
    /// Starts the stream with `open` (the client's `advance_stream` over the
    /// requests to come); nothing is awaited until the first call.
    pub fn open<F, Fut>(open: F) -> Self
    where
        F: FnOnce(ReceiverStream<Req>) -> Fut,
        Fut: Future<Output = Result<Response<Streaming<Resp>>, Status>> + Send + 'static,
    {
        let (requests, rx) = mpsc::channel(1);
        Lockstep { requests, answers: Answers::Opening(Box::pin(open(ReceiverStream::new(rx)))) }
    }

    /// One Advance: the request out, its answer back.
    pub async fn call(&mut self, req: Req) -> Result<Called<Resp>, Status> {
        if self.requests.send(req).await.is_err() {
            return Err(Status::unavailable("the Advance stream is closed"));
        }
        if let Answers::Opening(o) = &mut self.answers {
            match o.await {
                Ok(r) => self.answers = Answers::Open(r.into_inner()),
                Err(s) if s.code() == Code::Unimplemented => return Ok(Called::Unimplemented),
                Err(s) => return Err(s),
            }
        }
        let Answers::Open(answers) = &mut self.answers else { unreachable!("opened above") };
        match answers.message().await? {
            Some(r) => Ok(Called::Answer(Response::new(r))),
            None => Err(Status::unavailable("the solver ended its Advance stream")),
        }
    }
}
