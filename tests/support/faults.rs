//! A fault-injecting TCP proxy on loopback for the network-fault tests: it listens on
//! 127.0.0.1 and forwards every connection to a port of 127.0.0.1, and on command adds
//! latency each way, resets a share of its connections mid-stream, or blackholes (accepts
//! and forwards nothing, new connections included) until healed.
//!
//! A blackhole holds bytes rather than dropping them, as a network partition does to TCP:
//! the sender's retransmissions deliver them once the path heals, unless a side gave the
//! connection up first (its keepalive or its own deadline). A reset closes both sockets with
//! zero linger, so each peer sees an RST, not an orderly end. Only 127.0.0.0/8 addresses.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{mpsc, watch};
use tokio::task::{AbortHandle, JoinHandle};
use tokio::time::Instant;

/// What the proxy does to its traffic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// Forward as it comes.
    None,
    /// Hold every chunk this long before forwarding it, each way.
    Latency(Duration),
    /// Every `every`, reset each live connection with probability `share` (a deterministic
    /// draw: the same sequence of connections gives the same resets).
    Resets { share: f64, every: Duration },
    /// Forward nothing, and connect nothing upstream, until the fault changes.
    Blackhole,
}

/// One forwarded connection: its two pumps, aborted together by a reset.
struct Conn {
    tasks: Vec<AbortHandle>,
}

impl Conn {
    fn finished(&self) -> bool {
        self.tasks.iter().all(AbortHandle::is_finished)
    }
}

#[derive(Default)]
struct Shared {
    conns: Mutex<Vec<Conn>>,
    accepted: AtomicU64,
    resets: AtomicU64,
    /// Bytes forwarded towards the upstream (the coordinator), and back.
    upstream_bytes: AtomicU64,
    downstream_bytes: AtomicU64,
}

impl Shared {
    /// Resets the connections `pick` chooses among the live ones; returns how many.
    fn reset(&self, mut pick: impl FnMut() -> bool) -> usize {
        let mut conns = self.conns.lock().expect("lock");
        conns.retain(|c| !c.finished());
        let mut n = 0;
        conns.retain(|c| {
            if pick() {
                for t in &c.tasks {
                    t.abort();
                }
                n += 1;
                false
            } else {
                true
            }
        });
        self.resets.fetch_add(n as u64, Ordering::Relaxed);
        n
    }
}

/// A running proxy; dropping it closes everything it holds.
pub struct FaultProxy {
    /// `http://127.0.0.1:PORT`, for a client's or worker's `--coordinator`.
    pub addr: String,
    pub port: u16,
    fault: watch::Sender<Fault>,
    shared: Arc<Shared>,
    tasks: Vec<JoinHandle<()>>,
}

impl FaultProxy {
    /// A proxy on a free port of 127.0.0.1 forwarding to `127.0.0.1:target_port`.
    pub async fn start(target_port: u16) -> FaultProxy {
        let listener = TcpListener::bind("127.0.0.1:0")
            .await
            .expect("bind 127.0.0.1");
        let port = listener.local_addr().unwrap().port();
        let (fault, _) = watch::channel(Fault::None);
        let shared = Arc::new(Shared::default());
        let accept = {
            let (fault, shared) = (fault.subscribe(), shared.clone());
            tokio::spawn(accept_loop(listener, target_port, fault, shared))
        };
        let ticker = {
            let (fault, shared) = (fault.subscribe(), shared.clone());
            tokio::spawn(reset_loop(fault, shared))
        };
        FaultProxy {
            addr: format!("http://127.0.0.1:{port}"),
            port,
            fault,
            shared,
            tasks: vec![accept, ticker],
        }
    }

    /// Switches to `fault` (a blackhole's held bytes flow again when it ends).
    pub fn set(&self, fault: Fault) {
        self.fault.send_replace(fault);
    }

    /// Resets every live connection now; returns how many.
    pub fn reset_all(&self) -> usize {
        self.shared.reset(|| true)
    }

    /// Connections accepted so far.
    pub fn accepted(&self) -> u64 {
        self.shared.accepted.load(Ordering::Relaxed)
    }

    /// Connections reset so far.
    pub fn resets(&self) -> u64 {
        self.shared.resets.load(Ordering::Relaxed)
    }

    /// Bytes forwarded so far: (towards the coordinator, back from it).
    pub fn bytes(&self) -> (u64, u64) {
        (
            self.shared.upstream_bytes.load(Ordering::Relaxed),
            self.shared.downstream_bytes.load(Ordering::Relaxed),
        )
    }
}

impl Drop for FaultProxy {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
        self.shared.reset(|| true);
    }
}

/// Waits while the fault is a blackhole.
async fn while_blackholed(fault: &mut watch::Receiver<Fault>) {
    while *fault.borrow_and_update() == Fault::Blackhole {
        if fault.changed().await.is_err() {
            std::future::pending::<()>().await;
        }
    }
}

async fn accept_loop(
    listener: TcpListener,
    target_port: u16,
    fault: watch::Receiver<Fault>,
    shared: Arc<Shared>,
) {
    loop {
        let Ok((client, _)) = listener.accept().await else {
            continue;
        };
        shared.accepted.fetch_add(1, Ordering::Relaxed);
        let (fault, shared2) = (fault.clone(), shared.clone());
        // Connecting upstream waits out a blackhole; the pumps are registered once running.
        tokio::spawn(async move {
            let mut f = fault.clone();
            while_blackholed(&mut f).await;
            let Ok(upstream) = TcpStream::connect(("127.0.0.1", target_port)).await else {
                return;
            };
            for s in [&client, &upstream] {
                let _ = s.set_nodelay(true);
                // A reset, which drops the sockets, then sends an RST.
                let _ = s.set_zero_linger();
            }
            let (cr, cw) = client.into_split();
            let (ur, uw) = upstream.into_split();
            let mut tasks = Vec::new();
            for (r, w, upstream) in [(cr, uw, true), (ur, cw, false)] {
                let (tx, rx) = mpsc::unbounded_channel();
                let counted = (shared2.clone(), upstream);
                tasks.push(tokio::spawn(read_side(r, tx, fault.clone())).abort_handle());
                tasks.push(tokio::spawn(write_side(w, rx, fault.clone(), counted)).abort_handle());
            }
            shared2.conns.lock().expect("lock").push(Conn { tasks });
        });
    }
}

/// Reads one direction into the delay line, holding off while blackholed.
async fn read_side(
    mut r: tokio::net::tcp::OwnedReadHalf,
    tx: mpsc::UnboundedSender<(Instant, Vec<u8>)>,
    mut fault: watch::Receiver<Fault>,
) {
    let mut buf = vec![0u8; 64 * 1024];
    loop {
        while_blackholed(&mut fault).await;
        match r.read(&mut buf).await {
            Ok(0) | Err(_) => return,
            Ok(n) => {
                if tx.send((Instant::now(), buf[..n].to_vec())).is_err() {
                    return;
                }
            }
        }
    }
}

/// Writes one direction from the delay line, each chunk once its latency has passed and no
/// blackhole holds it; ends the direction (FIN) when the reader did.
async fn write_side(
    mut w: tokio::net::tcp::OwnedWriteHalf,
    mut rx: mpsc::UnboundedReceiver<(Instant, Vec<u8>)>,
    mut fault: watch::Receiver<Fault>,
    (shared, upstream): (Arc<Shared>, bool),
) {
    let counter = if upstream {
        &shared.upstream_bytes
    } else {
        &shared.downstream_bytes
    };
    while let Some((at, bytes)) = rx.recv().await {
        let latency = match *fault.borrow() {
            Fault::Latency(d) => Some(d),
            _ => None,
        };
        if let Some(d) = latency {
            tokio::time::sleep_until(at + d).await;
        }
        while_blackholed(&mut fault).await;
        if w.write_all(&bytes).await.is_err() {
            return;
        }
        counter.fetch_add(bytes.len() as u64, Ordering::Relaxed);
    }
    let _ = w.shutdown().await;
}

/// The `Resets` fault's ticks.
async fn reset_loop(mut fault: watch::Receiver<Fault>, shared: Arc<Shared>) {
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    loop {
        let current = *fault.borrow_and_update();
        match current {
            Fault::Resets { share, every } => {
                tokio::select! {
                    _ = tokio::time::sleep(every) => {
                        shared.reset(|| {
                            seed ^= seed << 13;
                            seed ^= seed >> 7;
                            seed ^= seed << 17;
                            ((seed >> 11) as f64 / (1u64 << 53) as f64) < share
                        });
                    }
                    r = fault.changed() => if r.is_err() { return },
                }
            }
            _ => {
                if fault.changed().await.is_err() {
                    return;
                }
            }
        }
    }
}
