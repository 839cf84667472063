//! The Modbus TCP server of the emulator: the state shared between threads, one service per
//! connection (unit id, reply latency [s], reply faults), the free-running plant clock of one
//! step per map period [s], and the listener that a disconnect fault closes.

use super::state::State;
use super::writer::Connection;
use std::future::Future;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use tokio_modbus::{ExceptionCode, Response, SlaveRequest};

/// The emulated rig and the flags its threads share.
pub(super) struct Shared {
    pub(super) state: Mutex<State>,
    pub(super) stop: AtomicBool,
    pub(super) connections: AtomicU64,
}

impl Shared {
    pub(super) fn lock(&self) -> MutexGuard<'_, State> {
        // A panic while holding the lock cannot leave the registers half-written in a way
        // that matters for an emulator: keep serving.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

type Reply = Pin<Box<dyn Future<Output = Result<Option<Response>, ExceptionCode>> + Send>>;

/// One connection's server side; dropped when the connection closes.
pub(super) struct Service {
    pub(super) shared: Arc<Shared>,
    pub(super) unit_id: u8,
    pub(super) latency_s: f64,
    pub(super) connection: Connection,
    /// Its writes refused so far.
    pub(super) refused: AtomicU64,
}

impl Drop for Service {
    fn drop(&mut self) {
        let mut s = self.shared.lock();
        if s.writer.is_some_and(|w| w.id == self.connection.id) {
            s.writer = None;
            tracing::info!(
                "rig emulator: writer {} disconnected; the next to write becomes the writer",
                self.connection.peer
            );
        }
    }
}

impl tokio_modbus::server::Service for Service {
    type Request = SlaveRequest<'static>;
    type Response = Option<Response>;
    type Exception = ExceptionCode;
    type Future = Reply;

    fn call(&self, req: Self::Request) -> Self::Future {
        if req.slave != self.unit_id {
            return Box::pin(std::future::ready(Err(ExceptionCode::GatewayTargetDevice)));
        }
        let (delay, result) = {
            let mut s = self.shared.lock();
            match s.reply_delay_s() {
                None => {
                    s.requests += 1;
                    return Box::pin(std::future::ready(Ok(None)));
                }
                Some(d) => (d + self.latency_s, s.handle(req.request, self)),
            }
        };
        let result = result.map(Some);
        if delay > 0.0 {
            Box::pin(async move {
                tokio::time::sleep(Duration::from_secs_f64(delay)).await;
                result
            })
        } else {
            Box::pin(std::future::ready(result))
        }
    }
}

/// Step the plant every `period_s` on the monotonic clock until asked to stop.
pub(super) fn free_run(shared: &Shared, period_s: f64) {
    let start = Instant::now();
    let mut k: u64 = 0;
    while !shared.stop.load(Ordering::SeqCst) {
        k += 1;
        let deadline = Duration::from_secs_f64(k as f64 * period_s);
        if let Some(wait) = deadline.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        shared.lock().step();
    }
}

/// Serve the map on `listener` until asked to stop or a disconnect fault closes it.
pub(super) async fn serve(
    listener: std::net::TcpListener,
    shared: Arc<Shared>,
    unit_id: u8,
    latency_s: f64,
) {
    let Ok(listener) = tokio::net::TcpListener::from_std(listener) else {
        return;
    };
    let server = tokio_modbus::server::tcp::Server::new(listener);
    let sh = shared.clone();
    let new_service = move |peer: SocketAddr| {
        let id = sh.connections.fetch_add(1, Ordering::Relaxed);
        Ok(Some(Service {
            shared: sh.clone(),
            unit_id,
            latency_s,
            connection: Connection { id, peer },
            refused: AtomicU64::new(0),
        }))
    };
    let on_connected = |stream: tokio::net::TcpStream, addr| {
        let svc = new_service.clone();
        // Replies go out at once (no Nagle coalescing behind an unacknowledged segment).
        let _ = stream.set_nodelay(true);
        async move { tokio_modbus::server::tcp::accept_tcp_connection(stream, addr, svc) }
    };
    let sh = shared.clone();
    let abort = async move {
        loop {
            if sh.stop.load(Ordering::SeqCst) || sh.lock().disconnect {
                break;
            }
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
    };
    let _ = server.serve_until(&on_connected, |_err| {}, abort).await;
    shared.lock().disconnected = true;
    // Keep the thread (and its runtime) until asked to stop, so a disconnect stays a
    // disconnect instead of a server restart.
    while !shared.stop.load(Ordering::SeqCst) {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}
