//! The view's HTTP server: std only, one thread to accept and one short-lived thread per
//! connection, `Connection: close` on every answer. It binds 127.0.0.1 unless told
//! otherwise, and while bound to a loopback address it answers only requests whose
//! `Host` is a loopback name (so a web page elsewhere cannot read the session through a
//! rebound DNS name).
//!
//! Routes: `/` (the page), `/viewer.js`, `/three.module.js` (three.js, vendored),
//! `/three-LICENSE.txt`, `/session.json[?since=N]` (see [`LiveSession::json_since`]).

use std::io::{Read, Write};
use std::net::{IpAddr, Ipv4Addr, Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use crate::assets;
use crate::error::ViewError;
use crate::live::LiveSession;

/// The port `waldo view` listens on unless told otherwise.
pub const DEFAULT_PORT: u16 = 8765;

/// Most connections served at once; more get `503`.
const MAX_CONNECTIONS: usize = 32;

/// Where to listen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServeOptions {
    /// Address to bind; 127.0.0.1 by default. Anything else exposes the session to the
    /// network and must be asked for explicitly.
    pub bind: IpAddr,
    /// Port; 0 picks a free one.
    pub port: u16,
}

impl Default for ServeOptions {
    fn default() -> Self {
        ServeOptions { bind: IpAddr::V4(Ipv4Addr::LOCALHOST), port: DEFAULT_PORT }
    }
}

/// A running server; stops when dropped or on [`stop`](Self::stop).
pub struct ViewServer {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl ViewServer {
    /// The address it listens on (with the real port when 0 was asked).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address (`http://127.0.0.1:PORT/`).
    pub fn url(&self) -> String {
        let host = if self.addr.ip().is_unspecified() { IpAddr::V4(Ipv4Addr::LOCALHOST) } else { self.addr.ip() };
        format!("http://{}/", SocketAddr::new(host, self.addr.port()))
    }

    /// Stop accepting and wait for the accept thread to end.
    pub fn stop(mut self) {
        self.shutdown();
    }

    /// Block until the server stops (it only stops when stopped from another thread or
    /// the process ends).
    pub fn wait(mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        // Wake the blocking accept.
        let wake = if self.addr.ip().is_unspecified() {
            SocketAddr::new(
                if self.addr.is_ipv4() { IpAddr::V4(Ipv4Addr::LOCALHOST) } else { "::1".parse().unwrap() },
                self.addr.port(),
            )
        } else {
            self.addr
        };
        let _ = TcpStream::connect_timeout(&wake, Duration::from_millis(500));
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for ViewServer {
    fn drop(&mut self) {
        if self.thread.is_some() {
            self.shutdown();
        }
    }
}

/// Start serving `session` in a background thread.
pub fn serve(session: LiveSession, opts: &ServeOptions) -> Result<ViewServer, ViewError> {
    let want = SocketAddr::new(opts.bind, opts.port);
    let listener = TcpListener::bind(want).map_err(|source| ViewError::Bind { addr: want.to_string(), source })?;
    let addr = listener.local_addr().map_err(|source| ViewError::Bind { addr: want.to_string(), source })?;
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let loopback = addr.ip().is_loopback();
    let active = Arc::new(AtomicUsize::new(0));
    let thread = std::thread::Builder::new()
        .name("waldo-view".into())
        .spawn(move || {
            for conn in listener.incoming() {
                if stop2.load(Ordering::SeqCst) {
                    break;
                }
                let Ok(stream) = conn else { continue };
                if active.load(Ordering::SeqCst) >= MAX_CONNECTIONS {
                    let mut s = stream;
                    let _ = respond(&mut s, 503, "text/plain", b"busy", false, "GET");
                    continue;
                }
                active.fetch_add(1, Ordering::SeqCst);
                let (session, mine) = (session.clone(), active.clone());
                let spawned = std::thread::Builder::new().name("waldo-view-conn".into()).spawn(move || {
                    handle(stream, &session, loopback, addr.port());
                    mine.fetch_sub(1, Ordering::SeqCst);
                });
                if spawned.is_err() {
                    // No thread for it: the stream was dropped with the closure.
                    active.fetch_sub(1, Ordering::SeqCst);
                }
            }
        })
        .map_err(|source| ViewError::Bind { addr: addr.to_string(), source })?;
    Ok(ViewServer { addr, stop, thread: Some(thread) })
}

/// Whether a `Host` header names this machine's loopback interface.
fn loopback_host(host: &str, port: u16) -> bool {
    let h = host.trim().to_ascii_lowercase();
    let name = match h.rsplit_once(':') {
        Some((n, p)) if !n.ends_with(':') && p.chars().all(|c| c.is_ascii_digit()) => {
            if p.parse::<u16>().ok() != Some(port) {
                return false;
            }
            n.to_string()
        }
        _ => h,
    };
    matches!(name.as_str(), "127.0.0.1" | "localhost" | "[::1]")
}

fn handle(mut stream: TcpStream, session: &LiveSession, loopback: bool, port: u16) {
    let _ = stream.set_read_timeout(Some(Duration::from_secs(10)));
    let _ = stream.set_write_timeout(Some(Duration::from_secs(30)));
    let mut buf = Vec::with_capacity(2048);
    let mut chunk = [0u8; 2048];
    // The request head (we take no bodies).
    loop {
        match stream.read(&mut chunk) {
            Ok(0) => return,
            Ok(n) => {
                buf.extend_from_slice(&chunk[..n]);
                if buf.windows(4).any(|w| w == b"\r\n\r\n") {
                    break;
                }
                if buf.len() > 16 * 1024 {
                    let _ = respond(&mut stream, 431, "text/plain", b"request head too large", false, "GET");
                    return;
                }
            }
            Err(_) => return,
        }
    }
    let head = String::from_utf8_lossy(&buf);
    let mut lines = head.split("\r\n");
    let request = lines.next().unwrap_or("");
    let mut parts = request.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or("/"));
    let host = lines
        .filter_map(|l| l.split_once(':'))
        .find(|(k, _)| k.trim().eq_ignore_ascii_case("host"))
        .map(|(_, v)| v.trim().to_string());
    if method != "GET" && method != "HEAD" {
        let _ = respond(&mut stream, 405, "text/plain", b"only GET and HEAD", false, method);
        return;
    }
    if loopback && !host.as_deref().map(|h| loopback_host(h, port)).unwrap_or(false) {
        let _ = respond(&mut stream, 403, "text/plain", b"this server answers only to a loopback Host", false, method);
        return;
    }
    let (path, query) = target.split_once('?').unwrap_or((target, ""));
    let _ = match path {
        "/" | "/index.html" => {
            respond(&mut stream, 200, "text/html; charset=utf-8", assets::INDEX_HTML.as_bytes(), false, method)
        }
        "/viewer.js" => {
            respond(&mut stream, 200, "text/javascript; charset=utf-8", assets::VIEWER_JS.as_bytes(), false, method)
        }
        "/three.module.js" => {
            respond(&mut stream, 200, "text/javascript; charset=utf-8", assets::THREE_JS.as_bytes(), true, method)
        }
        "/three-LICENSE.txt" => {
            respond(&mut stream, 200, "text/plain; charset=utf-8", assets::THREE_LICENSE.as_bytes(), true, method)
        }
        "/session.json" => {
            let since = query
                .split('&')
                .filter_map(|kv| kv.split_once('='))
                .find(|(k, _)| *k == "since")
                .and_then(|(_, v)| v.parse::<usize>().ok())
                .unwrap_or(0);
            let body = session.json_since(since);
            respond(&mut stream, 200, "application/json", &body, false, method)
        }
        "/favicon.ico" => respond(&mut stream, 204, "image/x-icon", b"", true, method),
        _ => respond(&mut stream, 404, "text/plain", b"not found", false, method),
    };
    let _ = stream.flush();
    let _ = stream.shutdown(Shutdown::Both);
}

fn respond(
    s: &mut TcpStream,
    code: u16,
    ctype: &str,
    body: &[u8],
    cacheable: bool,
    method: &str,
) -> std::io::Result<()> {
    let reason = match code {
        200 => "OK",
        204 => "No Content",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        431 => "Request Header Fields Too Large",
        _ => "Service Unavailable",
    };
    let cache = if cacheable { "max-age=3600" } else { "no-store" };
    let head = format!(
        "HTTP/1.1 {code} {reason}\r\nContent-Type: {ctype}\r\nContent-Length: {}\r\nCache-Control: {cache}\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    s.write_all(head.as_bytes())?;
    if method != "HEAD" {
        s.write_all(body)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_hosts() {
        assert!(loopback_host("127.0.0.1:8765", 8765));
        assert!(loopback_host("localhost:8765", 8765));
        assert!(loopback_host("[::1]:8765", 8765));
        assert!(loopback_host("localhost", 8765));
        assert!(!loopback_host("evil.example:8765", 8765));
        assert!(!loopback_host("127.0.0.1:9999", 8765));
        assert!(!loopback_host("127.0.0.1.evil.example", 8765));
    }
}
