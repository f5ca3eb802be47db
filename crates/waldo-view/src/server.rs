//! The view's HTTP server: std only, one thread to accept and one short-lived thread per
//! connection, `Connection: close` on every answer. It binds 127.0.0.1 unless told
//! otherwise.
//!
//! Routes: `/` (the page), `/viewer.js`, `/three.module.js` (three.js, vendored),
//! `/three-LICENSE.txt`, `/session.json[?since=N]` (see [`LiveSession::json_since`]), and
//! for a session with a URDF robot hand `/mesh/K/NAME`, the mesh files of its
//! [`MeshFiles`] allow-list ([`serve_with_meshes`]): a path that is not exactly one of the
//! list's URLs is a `404`, and no part of a request is ever used as a file path.
//!
//! **Host rule.** A request must name this server in its `Host` (so a web page elsewhere
//! cannot read the session through a DNS name rebound to this machine):
//! - reached on a loopback address (127.0.0.0/8, `::1`): `localhost` or any loopback
//!   address literal (`127.0.0.2`, `[::1]`);
//! - reached on another address: that address literal, as the printed URL writes it
//!   (bound to 0.0.0.0 or `::`, the address of the interface the client reached). Names
//!   are refused: open the page by its address.
//!
//! The port, when given, must be the server's; [`ViewServer::url`] always passes. A
//! missing `Host` (HTTP/1.1), more than one, or one that is not `host[:port]` is a `400`;
//! a `Host` naming something else, or none on HTTP/1.0, a `403`.
//!
//! **Limits.** A client has [`HEAD_TIMEOUT`] (2 s) from connecting to send its whole
//! request head, of at most [`MAX_HEAD`] (16 KiB, else `431`), and [`WRITE_TIMEOUT`]
//! (10 s) to read the answer; a connection that misses either is closed. At most
//! [`MAX_PER_PEER`] connections per client address (per /64 for IPv6) and
//! [`MAX_CONNECTIONS`] in all are open: a new connection is always taken, and when a cap
//! is reached the oldest one that is still waiting for its head (or, if none is, the
//! oldest) is closed. A browser sends its request whole at once, so it is never the one
//! waiting: idle connections never keep a complete request out, and on loopback, where
//! every client is 127.0.0.1, a process holding hundreds of them only pushes out its own.

use std::io::{ErrorKind, Read, Write};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::assets;
use crate::error::ViewError;
use crate::live::LiveSession;
use crate::robot_hand::{MeshFiles, MAX_MESH_BYTES};

/// The port `waldo view` listens on unless told otherwise.
pub const DEFAULT_PORT: u16 = 8765;

/// Most connections open at once; past it the oldest waiting one is closed.
pub const MAX_CONNECTIONS: usize = 256;

/// Most connections open at once from one client address (one /64 for IPv6).
pub const MAX_PER_PEER: usize = 64;

/// Time from connecting to the end of the request head.
pub const HEAD_TIMEOUT: Duration = Duration::from_secs(2);

/// Longest request head, in bytes.
pub const MAX_HEAD: usize = 16 * 1024;

/// Time to write an answer.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(10);

/// After answering, how long (and how many bytes) unread input is drained so that the
/// close does not reset the connection before the client has read the answer.
const LINGER: Duration = Duration::from_millis(500);
const LINGER_BYTES: usize = 64 * 1024;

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

    /// The page's address (`http://127.0.0.1:PORT/`; bound to 0.0.0.0 or `::`, the
    /// loopback address of that family).
    pub fn url(&self) -> String {
        format!("http://{}/", self.reachable())
    }

    /// Stop accepting, close the open connections and wait for the accept thread to end.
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

    /// An address a client on this machine can connect to.
    fn reachable(&self) -> SocketAddr {
        let ip = match self.addr.ip() {
            IpAddr::V4(a) if a.is_unspecified() => IpAddr::V4(Ipv4Addr::LOCALHOST),
            IpAddr::V6(a) if a.is_unspecified() => IpAddr::V6(Ipv6Addr::LOCALHOST),
            ip => ip,
        };
        SocketAddr::new(ip, self.addr.port())
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        // Wake the blocking accept.
        let _ = TcpStream::connect_timeout(&self.reachable(), Duration::from_millis(500));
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

/// What every connection thread shares.
struct Shared {
    session: LiveSession,
    meshes: MeshFiles,
    conns: Conns,
    /// The bound address (the Host rule's fallback when a connection's own is unknown).
    addr: SocketAddr,
}

/// Start serving `session` in a background thread.
pub fn serve(session: LiveSession, opts: &ServeOptions) -> Result<ViewServer, ViewError> {
    serve_with_meshes(session, MeshFiles::default(), opts)
}

/// [`serve`], with the mesh files a robot hand's session names (and no other files).
pub fn serve_with_meshes(
    session: LiveSession,
    meshes: MeshFiles,
    opts: &ServeOptions,
) -> Result<ViewServer, ViewError> {
    let want = SocketAddr::new(opts.bind, opts.port);
    let listener = TcpListener::bind(want).map_err(|source| ViewError::Bind { addr: want.to_string(), source })?;
    let addr = listener.local_addr().map_err(|source| ViewError::Bind { addr: want.to_string(), source })?;
    let stop = Arc::new(AtomicBool::new(false));
    let shared = Arc::new(Shared { session, meshes, conns: Conns::default(), addr });
    let flag = stop.clone();
    let thread = std::thread::Builder::new()
        .name("waldo-view".into())
        .spawn(move || accept_loop(&listener, &shared, &flag))
        .map_err(|source| ViewError::Bind { addr: addr.to_string(), source })?;
    Ok(ViewServer { addr, stop, thread: Some(thread) })
}

/// Take connections until stopped, then close those still open.
fn accept_loop(listener: &TcpListener, shared: &Arc<Shared>, stop: &AtomicBool) {
    for conn in listener.incoming() {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        match conn {
            Ok(stream) => start(stream, shared),
            // Out of descriptors or the like: do not spin.
            Err(_) => std::thread::sleep(Duration::from_millis(10)),
        }
    }
    shared.conns.close_all();
}

/// Register a connection (making room if a cap is reached) and serve it on its own thread.
fn start(stream: TcpStream, shared: &Arc<Shared>) {
    let accepted = Instant::now();
    let Ok(peer) = stream.peer_addr() else { return };
    let stream = Arc::new(stream);
    let id = shared.conns.admit(peer_group(peer.ip()), stream.clone());
    let mine = shared.clone();
    let spawned = std::thread::Builder::new().name("waldo-view-conn".into()).spawn(move || {
        let _leave = Leave(&mine.conns, id);
        handle(&stream, &mine, id, accepted);
    });
    if spawned.is_err() {
        // No thread for it: the closure, and with it the stream, is gone.
        shared.conns.leave(id);
    }
}

/// The address a connection counts against: the client's, or its /64 for IPv6.
fn peer_group(ip: IpAddr) -> IpAddr {
    match ip.to_canonical() {
        IpAddr::V6(a) if !a.is_loopback() => IpAddr::V6(Ipv6Addr::from(a.to_bits() & !((1u128 << 64) - 1))),
        ip => ip,
    }
}

/// The open connections, oldest first.
#[derive(Default)]
struct Conns {
    table: Mutex<Table>,
}

#[derive(Default)]
struct Table {
    next: u64,
    slots: Vec<Slot>,
}

struct Slot {
    id: u64,
    group: IpAddr,
    stream: Arc<TcpStream>,
    /// Its request head is in and it is being answered.
    answering: bool,
}

impl Conns {
    fn lock(&self) -> MutexGuard<'_, Table> {
        // Every change below is one push, removal or assignment: a panic cannot leave
        // the table half made.
        self.table.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Register a new connection, first closing one of its group's, then one of all,
    /// when a cap is reached.
    fn admit(&self, group: IpAddr, stream: Arc<TcpStream>) -> u64 {
        let mut t = self.lock();
        if t.slots.iter().filter(|s| s.group == group).count() >= MAX_PER_PEER {
            t.evict(|s| s.group == group);
        }
        if t.slots.len() >= MAX_CONNECTIONS {
            t.evict(|_| true);
        }
        t.next += 1;
        let id = t.next;
        t.slots.push(Slot { id, group, stream, answering: false });
        id
    }

    /// Mark a connection as being answered (or done answering).
    fn answering(&self, id: u64, yes: bool) {
        if let Some(s) = self.lock().slots.iter_mut().find(|s| s.id == id) {
            s.answering = yes;
        }
    }

    /// Forget a connection whose thread ends.
    fn leave(&self, id: u64) {
        self.lock().slots.retain(|s| s.id != id);
    }

    /// Close every open connection (their threads then end).
    fn close_all(&self) {
        for s in self.lock().slots.drain(..) {
            let _ = s.stream.shutdown(Shutdown::Both);
        }
    }
}

impl Table {
    /// Close the oldest matching connection that is not being answered, or failing
    /// that the oldest matching one.
    fn evict(&mut self, matches: impl Fn(&Slot) -> bool) {
        let waiting = self.slots.iter().position(|s| matches(s) && !s.answering);
        if let Some(i) = waiting.or_else(|| self.slots.iter().position(&matches)) {
            let _ = self.slots.remove(i).stream.shutdown(Shutdown::Both);
        }
    }
}

/// Forgets its connection when the connection's thread ends, however it ends.
struct Leave<'a>(&'a Conns, u64);

impl Drop for Leave<'_> {
    fn drop(&mut self) {
        self.0.leave(self.1);
    }
}

/// Read one request and answer it.
fn handle(stream: &TcpStream, shared: &Shared, id: u64, accepted: Instant) {
    let _ = stream.set_nodelay(true);
    let answer = match read_head(stream, accepted + HEAD_TIMEOUT) {
        Ok(head) => {
            shared.conns.answering(id, true);
            let local = stream.local_addr().map_or(shared.addr.ip(), |a| a.ip());
            answer(&String::from_utf8_lossy(&head), local, shared.addr.port(), &shared.session, &shared.meshes)
        }
        Err(HeadError::TooLarge) => Answer::text(431, "request head too large"),
        // Closed, failed or too slow: nothing to say.
        Err(HeadError::Dropped) => return,
    };
    let _ = respond(stream, &answer, Instant::now() + WRITE_TIMEOUT);
    shared.conns.answering(id, false);
    close(stream);
}

/// Why no request head came.
#[derive(Debug, PartialEq, Eq)]
enum HeadError {
    /// Longer than [`MAX_HEAD`].
    TooLarge,
    /// The client closed, failed or took longer than the deadline.
    Dropped,
}

/// The request head (without its closing blank line), read by `deadline`.
fn read_head(mut stream: &TcpStream, deadline: Instant) -> Result<Vec<u8>, HeadError> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 2048];
    loop {
        let left = time_left(deadline).map_err(|_| HeadError::Dropped)?;
        stream.set_read_timeout(Some(left)).map_err(|_| HeadError::Dropped)?;
        let n = match stream.read(&mut chunk) {
            Ok(0) => return Err(HeadError::Dropped),
            Ok(n) => n,
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(_) => return Err(HeadError::Dropped),
        };
        let from = buf.len().saturating_sub(3);
        buf.extend_from_slice(&chunk[..n]);
        if let Some(end) = buf[from..].windows(4).position(|w| w == b"\r\n\r\n").map(|p| from + p) {
            buf.truncate(end);
            return if end > MAX_HEAD { Err(HeadError::TooLarge) } else { Ok(buf) };
        }
        if buf.len() > MAX_HEAD {
            return Err(HeadError::TooLarge);
        }
    }
}

/// Time until `deadline`, or an error once it has passed.
fn time_left(deadline: Instant) -> std::io::Result<Duration> {
    deadline
        .checked_duration_since(Instant::now())
        .filter(|d| !d.is_zero())
        .ok_or_else(|| std::io::Error::from(ErrorKind::TimedOut))
}

/// An answer to send.
struct Answer {
    code: u16,
    ctype: &'static str,
    body: Body,
    cacheable: bool,
    /// A `HEAD` request: the head only.
    head_only: bool,
}

enum Body {
    Static(&'static [u8]),
    Shared(Arc<Vec<u8>>),
}

impl Answer {
    fn new(code: u16, ctype: &'static str, body: Body) -> Answer {
        Answer { code, ctype, body, cacheable: false, head_only: false }
    }

    /// A plain-text answer (an error, usually).
    fn text(code: u16, message: &'static str) -> Answer {
        Answer::new(code, "text/plain; charset=utf-8", Body::Static(message.as_bytes()))
    }

    fn bytes(&self) -> &[u8] {
        match &self.body {
            Body::Static(b) => b,
            Body::Shared(b) => b,
        }
    }
}

/// The answer to a request head.
fn answer(head: &str, local: IpAddr, port: u16, session: &LiveSession, meshes: &MeshFiles) -> Answer {
    match parse_head(head) {
        Ok(req) => Answer { head_only: req.method == "HEAD", ..answer_request(&req, local, port, session, meshes) },
        Err(why) => Answer::text(400, why),
    }
}

/// The answer to a well-formed request: refused unless it is a GET or HEAD whose `Host`
/// names this server, else its route's.
fn answer_request(req: &Request<'_>, local: IpAddr, port: u16, session: &LiveSession, meshes: &MeshFiles) -> Answer {
    if req.method != "GET" && req.method != "HEAD" {
        return Answer::text(405, "only GET and HEAD");
    }
    let Some(host) = req.host else { return Answer::text(403, "a Host naming this server is needed") };
    let Some((name, host_port)) = parse_host(host) else { return Answer::text(400, "a Host that is not host[:port]") };
    if !host_allowed(&name, local) || host_port.is_some_and(|p| p != port) {
        return Answer::text(403, "this server answers only to a Host that names it");
    }
    route(req.target, session, meshes)
}

/// The answer of a route.
fn route(target: &str, session: &LiveSession, meshes: &MeshFiles) -> Answer {
    let (path, query) = target.split_once('?').unwrap_or((target, ""));
    let (html, js) = ("text/html; charset=utf-8", "text/javascript; charset=utf-8");
    let asset = |ctype, text: &'static str, cacheable| Answer {
        cacheable,
        ..Answer::new(200, ctype, Body::Static(text.as_bytes()))
    };
    match path {
        "/" | "/index.html" => asset(html, assets::INDEX_HTML, false),
        "/viewer.js" => asset(js, assets::VIEWER_JS, false),
        "/three.module.js" => asset(js, assets::THREE_JS, true),
        "/three-LICENSE.txt" => asset("text/plain; charset=utf-8", assets::THREE_LICENSE, true),
        "/session.json" => {
            let since = query
                .split('&')
                .filter_map(|kv| kv.split_once('='))
                .find(|(k, _)| *k == "since")
                .and_then(|(_, v)| v.parse::<usize>().ok())
                .unwrap_or(0);
            Answer::new(200, "application/json", Body::Shared(session.json_since(since)))
        }
        "/favicon.ico" => Answer { cacheable: true, ..Answer::new(204, "image/x-icon", Body::Static(b"")) },
        _ => match meshes.get(path) {
            Some(m) => match read_mesh(&m.path) {
                Some(bytes) => Answer::new(200, m.format.content_type(), Body::Shared(Arc::new(bytes))),
                None => Answer::text(404, "the mesh file can no longer be read"),
            },
            None => Answer::text(404, "not found"),
        },
    }
}

/// A listed mesh file's bytes, at most [`MAX_MESH_BYTES`] of them.
fn read_mesh(path: &std::path::Path) -> Option<Vec<u8>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path).ok()?.take(MAX_MESH_BYTES + 1).read_to_end(&mut bytes).ok()?;
    (bytes.len() as u64 <= MAX_MESH_BYTES).then_some(bytes)
}

/// What the server uses of a request.
#[derive(Debug, PartialEq, Eq)]
struct Request<'a> {
    method: &'a str,
    target: &'a str,
    host: Option<&'a str>,
}

/// The request line and the `Host` of a head; an error names what is malformed.
fn parse_head(head: &str) -> Result<Request<'_>, &'static str> {
    let mut lines = head.split("\r\n");
    let (method, target, version) = request_line(lines.next().unwrap_or(""))?;
    let mut host = None;
    for line in lines {
        let (name, value) = header_field(line)?;
        if name.eq_ignore_ascii_case("host") && host.replace(value).is_some() {
            return Err("more than one Host");
        }
    }
    if host.is_none() && version == "HTTP/1.1" {
        return Err("no Host");
    }
    Ok(Request { method, target, host })
}

/// `METHOD TARGET HTTP/1.x`, split.
fn request_line(line: &str) -> Result<(&str, &str, &str), &'static str> {
    let mut parts = line.split(' ');
    match (parts.next(), parts.next(), parts.next(), parts.next()) {
        (Some(m), Some(t), Some(v), None)
            if is_token(m)
                && !t.is_empty()
                && !t.chars().any(|c| c.is_control())
                && matches!(v, "HTTP/1.0" | "HTTP/1.1") =>
        {
            Ok((m, t, v))
        }
        _ => Err("not a request line (METHOD TARGET HTTP/1.x)"),
    }
}

/// `Name: value`, split; a space before the colon or a folded line is refused
/// (RFC 9112 §5).
fn header_field(line: &str) -> Result<(&str, &str), &'static str> {
    let (name, value) = line.split_once(':').ok_or("a header line without a colon")?;
    if !is_token(name) {
        return Err("a header name that is not a token");
    }
    let value = value.trim_matches([' ', '\t']);
    if value.chars().any(|c| c.is_control() && c != '\t') {
        return Err("a control character in a header value");
    }
    Ok((name, value))
}

/// An HTTP token (RFC 9110 §5.6.2): a method or a header name.
fn is_token(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b"!#$%&'*+-.^_`|~".contains(&b))
}

/// What a `Host` names.
#[derive(Debug, PartialEq, Eq)]
enum HostName {
    Ip(IpAddr),
    Localhost,
    /// Any other name.
    Other,
}

/// A `Host` value split into its name and port; `None` when it is not `host[:port]`.
fn parse_host(value: &str) -> Option<(HostName, Option<u16>)> {
    let (name, rest) = if let Some(inner) = value.strip_prefix('[') {
        let (ip, rest) = inner.split_once(']')?;
        (HostName::Ip(IpAddr::V6(ip.parse().ok()?)), rest)
    } else {
        let (name, rest) = value.split_at(value.find(':').unwrap_or(value.len()));
        (reg_name(name)?, rest)
    };
    let port = match rest.strip_prefix(':') {
        None if rest.is_empty() => None,
        Some(p) if !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()) => Some(p.parse().ok()?),
        _ => return None,
    };
    Some((name, port))
}

/// An IPv4 address or a name (RFC 3986 reg-name characters).
fn reg_name(name: &str) -> Option<HostName> {
    let ok = |b: u8| b.is_ascii_alphanumeric() || b"-._~%!$&'()*+,;=".contains(&b);
    if name.is_empty() || !name.bytes().all(ok) {
        return None;
    }
    Some(match name.parse::<Ipv4Addr>() {
        Ok(ip) => HostName::Ip(IpAddr::V4(ip)),
        Err(_) if name.eq_ignore_ascii_case("localhost") => HostName::Localhost,
        Err(_) => HostName::Other,
    })
}

/// Whether a `Host` name names this server, reached on its address `local`: on loopback
/// `localhost` or a loopback address, elsewhere `local` itself.
fn host_allowed(name: &HostName, local: IpAddr) -> bool {
    let local = local.to_canonical();
    match name {
        HostName::Ip(ip) if local.is_loopback() => ip.to_canonical().is_loopback(),
        HostName::Ip(ip) => ip.to_canonical() == local,
        HostName::Localhost => local.is_loopback(),
        HostName::Other => false,
    }
}

/// Write an answer, all of it by `deadline`.
fn respond(stream: &TcpStream, a: &Answer, deadline: Instant) -> std::io::Result<()> {
    let body = a.bytes();
    let cache = if a.cacheable { "max-age=3600" } else { "no-store" };
    let head = format!(
        "HTTP/1.1 {} {}\r\nContent-Type: {}\r\nContent-Length: {}\r\nCache-Control: {cache}\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        a.code,
        reason(a.code),
        a.ctype,
        body.len()
    );
    write_by(stream, head.as_bytes(), deadline)?;
    if !a.head_only {
        write_by(stream, body, deadline)?;
    }
    Ok(())
}

fn reason(code: u16) -> &'static str {
    match code {
        200 => "OK",
        204 => "No Content",
        400 => "Bad Request",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        431 => "Request Header Fields Too Large",
        _ => "Error",
    }
}

/// Write all of `bytes` by `deadline` (a slow reader cannot stretch it).
fn write_by(mut stream: &TcpStream, mut bytes: &[u8], deadline: Instant) -> std::io::Result<()> {
    while !bytes.is_empty() {
        stream.set_write_timeout(Some(time_left(deadline)?))?;
        match stream.write(&bytes[..bytes.len().min(64 * 1024)]) {
            Ok(0) => return Err(ErrorKind::WriteZero.into()),
            Ok(n) => bytes = &bytes[n..],
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// End a connection after its answer: stop writing, then drain what the client still
/// sends for a moment, so that the close does not reset it before the answer is read.
fn close(mut stream: &TcpStream) {
    let _ = stream.shutdown(Shutdown::Write);
    let deadline = Instant::now() + LINGER;
    let (mut sink, mut drained) = ([0u8; 2048], 0);
    while drained < LINGER_BYTES {
        let Ok(left) = time_left(deadline) else { break };
        if stream.set_read_timeout(Some(left)).is_err() {
            break;
        }
        match stream.read(&mut sink) {
            Ok(0) | Err(_) => break,
            Ok(n) => drained += n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn allowed(host: &str, local: &str) -> bool {
        let local: IpAddr = local.parse().unwrap();
        parse_host(host).is_some_and(|(n, p)| host_allowed(&n, local) && matches!(p, None | Some(8765)))
    }

    #[test]
    fn loopback_hosts() {
        for local in ["127.0.0.1", "127.0.0.2", "::1"] {
            for host in ["127.0.0.1:8765", "localhost:8765", "LocalHost", "[::1]:8765", "localhost", "127.0.0.2:8765"] {
                assert!(allowed(host, local), "{host} on {local}");
            }
            for host in
                ["evil.example:8765", "127.0.0.1:9999", "127.0.0.1.evil.example", "10.0.0.1:8765", "localhost.:8765"]
            {
                assert!(!allowed(host, local), "{host} on {local}");
            }
        }
        assert!(allowed("[::ffff:127.0.0.1]:8765", "127.0.0.1"));
    }

    #[test]
    fn other_hosts_name_the_address_reached() {
        assert!(allowed("192.168.1.5:8765", "192.168.1.5"));
        assert!(allowed("192.168.1.5", "::ffff:192.168.1.5"));
        assert!(allowed("[2001:db8::5]:8765", "2001:db8::5"));
        for host in ["192.168.1.6:8765", "localhost:8765", "127.0.0.1:8765", "laptop.local:8765", "[2001:db8::6]"] {
            assert!(!allowed(host, "192.168.1.5") && !allowed(host, "2001:db8::5"), "{host}");
        }
    }

    #[test]
    fn host_syntax() {
        assert_eq!(parse_host("[::1]:80"), Some((HostName::Ip(IpAddr::V6(Ipv6Addr::LOCALHOST)), Some(80))));
        assert_eq!(parse_host("example.org"), Some((HostName::Other, None)));
        for bad in ["", ":80", "[::1", "[::1]x", "[nope]:80", "a:b:c", "host:", "host:+80", "host:99999", "a b", "a@b"]
        {
            assert_eq!(parse_host(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn heads() {
        let r = parse_head("GET /x HTTP/1.1\r\nhost:  a:1 \r\nAccept: */*").unwrap();
        assert_eq!(r, Request { method: "GET", target: "/x", host: Some("a:1") });
        assert_eq!(parse_head("GET / HTTP/1.0").unwrap().host, None);
        let bad = [
            "GET / HTTP/1.1",
            "GET / HTTP/1.1\r\nHost: a\r\nHost: a",
            "GET / HTTP/1.1\r\nHost: a\r\nHOST: b",
            "GET / HTTP/1.1\r\nHost : a",
            "GET / HTTP/1.1\r\nHost: a\r\n folded",
            "GET / HTTP/1.1\r\nHost: a\rb",
            "GET / HTTP/1.1\r\nno colon",
            "GET /  HTTP/1.1\r\nHost: a",
            "GET / HTTP/2.0\r\nHost: a",
            "GET /",
            "",
            "\u{0}\u{1}",
        ];
        for head in bad {
            assert!(parse_head(head).is_err(), "{head:?}");
        }
    }

    #[test]
    fn answers() {
        let (live, lo, none) = (LiveSession::default(), IpAddr::V4(Ipv4Addr::LOCALHOST), MeshFiles::default());
        let a = answer("HEAD /nope HTTP/1.1\r\nHost: localhost", lo, 8765, &live, &none);
        assert_eq!((a.code, a.head_only), (404, true));
        let a = answer("HEAD / HTTP/1.1\r\nHost: evil.example", lo, 8765, &live, &none);
        assert_eq!((a.code, a.head_only), (403, true));
        assert_eq!(answer("GET / HTTP/1.1\r\nHost: [::1]:8765", lo, 8765, &live, &none).code, 200);
        assert_eq!(answer("PUT / HTTP/1.1\r\nHost: localhost", lo, 8765, &live, &none).code, 405);
        assert_eq!(answer("GET / HTTP/1.1\r\nHost: local host", lo, 8765, &live, &none).code, 400);
    }

    #[test]
    fn any_head_gets_an_answer() {
        // Heads of pieces that matter to the parser, in a fixed pseudo-random order.
        let pieces = [
            "GET",
            "HEAD",
            " ",
            "/",
            "?since=",
            "9",
            "HTTP/1.1",
            "HTTP/1.0",
            "\r\n",
            ":",
            "Host",
            "[",
            "]",
            "::1",
            "127.0.0.2",
            "localhost",
            "\t",
            "\u{0}",
            "\u{fffd}",
            "é",
            "%",
            "@",
            "99999",
        ];
        let (live, lo, none) = (LiveSession::default(), IpAddr::V4(Ipv4Addr::LOCALHOST), MeshFiles::default());
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..20_000 {
            let mut head = String::new();
            for _ in 0..(x % 24) {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                head.push_str(pieces[(x % pieces.len() as u64) as usize]);
            }
            let code = answer(&head, lo, 8765, &live, &none).code;
            assert!(matches!(code, 200 | 204 | 400 | 403 | 404 | 405), "{head:?}: {code}");
        }
    }

    #[test]
    fn ipv6_peers_count_by_slash_64() {
        let a = peer_group("2001:db8:1:2:aaaa::1".parse().unwrap());
        assert_eq!(a, peer_group("2001:db8:1:2:bbbb::9".parse().unwrap()));
        assert_ne!(a, peer_group("2001:db8:1:3::1".parse().unwrap()));
        assert_eq!(peer_group("::ffff:10.0.0.1".parse().unwrap()), "10.0.0.1".parse::<IpAddr>().unwrap());
    }
}
