//! The viewer's accept loop: what one client, or many, may cost the process.
//!
//! Nobody needs a token to read the viewer, so nothing a client does may grow the process
//! without bound or hold it forever:
//!
//! * at most [`MAX_CONNECTIONS`] connections at once; one more gets a short `503` and is closed
//!   at once (no task, no buffer is spent on it);
//! * a request's head (request line and headers, at most [`MAX_HEAD_BYTES`] and
//!   [`MAX_HEADERS`] headers, else `431`) must arrive within [`HEADER_TIMEOUT`]: a slow-loris
//!   client, or an idle keep-alive connection, is closed after it;
//! * a response that makes no progress into the socket for [`WRITE_STALL_TIMEOUT`] (a client
//!   that stopped reading) drops the client; while it waits, the connection holds at most one
//!   frame plus [`CONNECTION_BUFFER_BYTES`];
//! * the live event streams have their own, smaller cap ([`MAX_EVENT_STREAMS`], see
//!   `server::events`).

use std::io;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll, ready};
use std::time::Duration;

use axum::Router;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{OwnedSemaphorePermit, Semaphore, watch};
use tokio::task::JoinSet;
use tokio::time::{Instant, Sleep};

/// Connections served at once.
pub const MAX_CONNECTIONS: usize = 64;
/// Live event streams (`GET /api/events`) served at once.
pub const MAX_EVENT_STREAMS: usize = 16;
/// Time a client has to send a request's head; also how long an idle connection stays open.
pub const HEADER_TIMEOUT: Duration = Duration::from_secs(10);
/// Time a response may make no progress into the socket before the client is dropped.
pub const WRITE_STALL_TIMEOUT: Duration = Duration::from_secs(10);
/// Largest request head (request line and headers), bytes.
pub const MAX_HEAD_BYTES: usize = 16 * 1024;
/// Most headers in a request.
pub const MAX_HEADERS: usize = 32;
/// Read and write buffer of one connection, bytes (hyper's smallest allowed is 8 KiB).
pub const CONNECTION_BUFFER_BYTES: usize = 64 * 1024;
/// Pause after a failed `accept` (e.g. out of file descriptors), so the loop does not spin.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(50);

/// What a client over the connection limit reads before the connection closes.
const BUSY: &[u8] = b"HTTP/1.1 503 Service Unavailable\r\ncontent-type: text/plain\r\n\
connection: close\r\nretry-after: 5\r\ncontent-length: 41\r\n\r\n\
viewer busy: too many connections, retry\n";

/// Serves `router` on `listener` until `closing` turns true; then asks every connection to
/// finish (live streams send their last frame and end) and waits for them. Dropping the
/// returned future (aborting its task) closes every connection at once.
pub async fn serve(listener: TcpListener, router: Router, closing: watch::Receiver<bool>) {
    let permits = Arc::new(Semaphore::new(MAX_CONNECTIONS));
    let mut connections = JoinSet::new();
    let mut stop = closing.clone();
    let shutdown = async move {
        let _ = stop.wait_for(|c| *c).await;
    };
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            () = &mut shutdown => break,
            Some(_) = connections.join_next(), if !connections.is_empty() => {}
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => match Arc::clone(&permits).try_acquire_owned() {
                    Ok(permit) => {
                        connections.spawn(connection(stream, router.clone(), closing.clone(), permit));
                    }
                    Err(_) => refuse(&stream),
                },
                Err(e) => {
                    tracing::debug!("viewer: accept failed: {e}");
                    tokio::time::sleep(ACCEPT_BACKOFF).await;
                }
            },
        }
    }
    drop(listener);
    while connections.join_next().await.is_some() {}
}

/// Answers a connection over the limit without reading it: one non-blocking write of a `503`
/// (whatever the socket takes), then the connection closes.
fn refuse(stream: &TcpStream) {
    let _ = stream.try_write(BUSY);
}

/// The HTTP/1 settings of every connection.
fn http1() -> hyper::server::conn::http1::Builder {
    let mut builder = hyper::server::conn::http1::Builder::new();
    builder
        .timer(TokioTimer::new())
        .header_read_timeout(HEADER_TIMEOUT)
        .max_buf_size(CONNECTION_BUFFER_BYTES)
        .max_header_size(MAX_HEAD_BYTES)
        .max_headers(MAX_HEADERS);
    builder
}

async fn connection(
    stream: TcpStream,
    router: Router,
    mut closing: watch::Receiver<bool>,
    _permit: OwnedSemaphorePermit,
) {
    let io = TokioIo::new(StallGuard::new(stream, WRITE_STALL_TIMEOUT));
    let conn = http1().serve_connection(io, TowerToHyperService::new(router));
    tokio::pin!(conn);
    let shutdown = async move {
        // The guard `wait_for` returns must not live across the awaits below.
        let _ = closing.wait_for(|c| *c).await;
    };
    let result = tokio::select! {
        r = conn.as_mut() => r,
        () = shutdown => {
            conn.as_mut().graceful_shutdown();
            conn.await
        }
    };
    if let Err(e) = result {
        // Timeouts, resets and malformed requests: the client's problem, not the mission's.
        tracing::debug!("viewer: connection ended: {e}");
    }
}

/// A socket whose writes fail with `TimedOut` once one has been pending (the peer's receive
/// window full) for longer than the stall limit: a client that stops reading is dropped
/// instead of holding its response in memory forever.
pub struct StallGuard<S> {
    inner: S,
    limit: Duration,
    timer: Pin<Box<Sleep>>,
    /// Whether `timer` runs (a write is pending since it was armed).
    armed: bool,
}

impl<S> StallGuard<S> {
    /// Guards `inner`: a write pending for more than `limit` fails.
    pub fn new(inner: S, limit: Duration) -> Self {
        StallGuard {
            inner,
            limit,
            timer: Box::pin(tokio::time::sleep(limit)),
            armed: false,
        }
    }

    /// Called when a write is pending: arms the timer on the first call, and fails once it
    /// expired. The timer's wake-up makes the connection write again, and so come back here.
    fn stalled(&mut self, cx: &mut Context<'_>) -> Poll<io::Error> {
        if !self.armed {
            self.armed = true;
            let deadline = Instant::now() + self.limit;
            self.timer.as_mut().reset(deadline);
        }
        ready!(self.timer.as_mut().poll(cx));
        Poll::Ready(io::Error::new(
            io::ErrorKind::TimedOut,
            "client stopped reading",
        ))
    }

    fn progress<T>(&mut self, cx: &mut Context<'_>, r: Poll<io::Result<T>>) -> Poll<io::Result<T>> {
        match r {
            Poll::Pending => self.stalled(cx).map(Err),
            done => {
                self.armed = false;
                done
            }
        }
    }
}

impl<S: AsyncRead + Unpin> AsyncRead for StallGuard<S> {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().inner).poll_read(cx, buf)
    }
}

impl<S: AsyncWrite + Unpin> AsyncWrite for StallGuard<S> {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        let r = Pin::new(&mut this.inner).poll_write(cx, buf);
        this.progress(cx, r)
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        let r = Pin::new(&mut this.inner).poll_write_vectored(cx, bufs);
        this.progress(cx, r)
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        let r = Pin::new(&mut this.inner).poll_flush(cx);
        this.progress(cx, r)
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        let r = Pin::new(&mut this.inner).poll_shutdown(cx);
        this.progress(cx, r)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use tokio::io::AsyncWriteExt;

    #[tokio::test]
    async fn a_write_that_never_progresses_fails_after_the_limit() {
        // A pipe whose reader never reads: the writer fills it, then waits.
        let (a, _b) = tokio::io::duplex(64);
        let limit = Duration::from_millis(300);
        let mut guarded = StallGuard::new(a, limit);
        let started = Instant::now();
        let err = guarded.write_all(&[0u8; 1024]).await.unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::TimedOut);
        // Not sooner than the limit; the upper bound only says it does end.
        let waited = started.elapsed();
        assert!(waited >= limit && waited < limit * 20, "{waited:?}");
    }

    #[tokio::test]
    async fn a_slow_reader_that_keeps_up_is_kept() {
        let (a, mut b) = tokio::io::duplex(64);
        let mut guarded = StallGuard::new(a, Duration::from_secs(2));
        // Reads 64 bytes every 20 ms: each write waits far less than the limit.
        let reader = tokio::spawn(async move {
            let mut buf = [0u8; 64];
            let mut total = 0;
            while total < 1024 {
                tokio::time::sleep(Duration::from_millis(20)).await;
                total += tokio::io::AsyncReadExt::read(&mut b, &mut buf)
                    .await
                    .unwrap();
            }
            total
        });
        guarded.write_all(&[0u8; 1024]).await.unwrap();
        drop(guarded);
        assert!(reader.await.unwrap() >= 1024);
    }
}
