//! A fault-injecting TCP proxy: forwards a link to its upstream, and can cut it (close every
//! connection at once and refuse new ones, as a link going down), slow it down (a fixed delay plus
//! random jitter on every chunk, order kept) and restore it.

use std::net::SocketAddr;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;
use tokio::task::JoinHandle;

/// What the link does now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinkState {
    Up,
    Cut,
    /// Every chunk is held `delay_ms` plus up to `jitter_ms` more.
    Slow {
        delay_ms: u64,
        jitter_ms: u64,
    },
}

pub struct Proxy {
    ip: std::net::IpAddr,
    port: u16,
    up: watch::Sender<LinkState>,
    accept: JoinHandle<()>,
}

impl Proxy {
    /// A proxy on a free loopback port forwarding to `upstream`.
    pub async fn start(upstream: SocketAddr) -> anyhow::Result<Proxy> {
        Self::start_on(std::net::Ipv4Addr::LOCALHOST, upstream).await
    }

    /// The same on a free port of `ip` (an address of this host, e.g. a veth end).
    pub async fn start_on(ip: std::net::Ipv4Addr, upstream: SocketAddr) -> anyhow::Result<Proxy> {
        let listener = TcpListener::bind((ip, 0)).await?;
        let ip = listener.local_addr()?.ip();
        let port = listener.local_addr()?.port();
        let (up, state) = watch::channel(LinkState::Up);
        let accept = tokio::spawn(async move {
            while let Ok((sock, _)) = listener.accept().await {
                if *state.borrow() == LinkState::Cut {
                    drop(sock); // the link is down: the connection dies at once
                    continue;
                }
                tokio::spawn(pump(sock, upstream, state.clone()));
            }
        });
        Ok(Proxy {
            ip,
            port,
            up,
            accept,
        })
    }

    pub fn endpoint(&self) -> String {
        format!("tcp/{}:{}", self.ip, self.port)
    }

    pub fn cut(&self) {
        self.up.send_replace(LinkState::Cut);
    }

    pub fn slow(&self, delay_ms: u64, jitter_ms: u64) {
        self.up.send_replace(LinkState::Slow {
            delay_ms,
            jitter_ms,
        });
    }

    pub fn restore(&self) {
        self.up.send_replace(LinkState::Up);
    }
}

impl Drop for Proxy {
    fn drop(&mut self) {
        self.cut();
        self.accept.abort();
    }
}

/// Copy both ways until either side closes or the link is cut.
async fn pump(client: TcpStream, upstream: SocketAddr, mut state: watch::Receiver<LinkState>) {
    let Ok(server) = TcpStream::connect(upstream).await else {
        return;
    };
    let _ = client.set_nodelay(true);
    let _ = server.set_nodelay(true);
    let (cr, cw) = client.into_split();
    let (sr, sw) = server.into_split();
    let a = one_way(cr, sw, state.clone());
    let b = one_way(sr, cw, state.clone());
    tokio::select! {
        _ = a => {}
        _ = b => {}
        _ = state.wait_for(|s| *s == LinkState::Cut) => {}
    }
}

/// Forward one direction chunk by chunk, holding each chunk as long as the link state says.
/// Chunks are delivered in order: a chunk never overtakes an earlier, longer-delayed one.
async fn one_way(
    mut from: tokio::net::tcp::OwnedReadHalf,
    mut to: tokio::net::tcp::OwnedWriteHalf,
    state: watch::Receiver<LinkState>,
) {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let (tx, mut rx) = tokio::sync::mpsc::channel::<(tokio::time::Instant, Vec<u8>)>(1024);
    let reader = async move {
        let mut buf = vec![0u8; 64 * 1024];
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut last_due = tokio::time::Instant::now();
        loop {
            let n = match from.read(&mut buf).await {
                Ok(0) | Err(_) => return,
                Ok(n) => n,
            };
            let hold = match *state.borrow() {
                LinkState::Slow {
                    delay_ms,
                    jitter_ms,
                } => {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    delay_ms
                        + if jitter_ms > 0 {
                            x % (jitter_ms + 1)
                        } else {
                            0
                        }
                }
                _ => 0,
            };
            let due = (tokio::time::Instant::now() + std::time::Duration::from_millis(hold))
                .max(last_due);
            last_due = due;
            if tx.send((due, buf[..n].to_vec())).await.is_err() {
                return;
            }
        }
    };
    let writer = async move {
        while let Some((due, chunk)) = rx.recv().await {
            tokio::time::sleep_until(due).await;
            if to.write_all(&chunk).await.is_err() {
                return;
            }
        }
    };
    tokio::join!(reader, writer);
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::io::{AsyncReadExt, AsyncWriteExt};

    #[tokio::test]
    async fn forwards_then_cuts_then_forwards_again() {
        let echo = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = echo.local_addr().unwrap();
        tokio::spawn(async move {
            while let Ok((mut s, _)) = echo.accept().await {
                tokio::spawn(async move {
                    let mut b = [0u8; 64];
                    while let Ok(n) = s.read(&mut b).await {
                        if n == 0 || s.write_all(&b[..n]).await.is_err() {
                            break;
                        }
                    }
                });
            }
        });
        let p = Proxy::start(addr).await.unwrap();
        let target = format!("127.0.0.1:{}", p.port);
        let mut c = TcpStream::connect(&target).await.unwrap();
        c.write_all(b"ping").await.unwrap();
        let mut b = [0u8; 4];
        c.read_exact(&mut b).await.unwrap();
        assert_eq!(&b, b"ping");
        p.cut();
        let mut rest = Vec::new();
        let n =
            tokio::time::timeout(std::time::Duration::from_secs(2), c.read_to_end(&mut rest)).await;
        assert!(
            matches!(n, Ok(Ok(0)) | Ok(Err(_))),
            "the cut closes the connection"
        );
        p.restore();
        let mut c = TcpStream::connect(&target).await.unwrap();
        c.write_all(b"pong").await.unwrap();
        c.read_exact(&mut b).await.unwrap();
        assert_eq!(&b, b"pong");
        // Slowed down: the echo takes at least the delay each way.
        p.slow(100, 20);
        let t = std::time::Instant::now();
        c.write_all(b"slow").await.unwrap();
        c.read_exact(&mut b).await.unwrap();
        assert_eq!(&b, b"slow");
        assert!(
            t.elapsed() >= std::time::Duration::from_millis(200),
            "{:?}",
            t.elapsed()
        );
    }
}
