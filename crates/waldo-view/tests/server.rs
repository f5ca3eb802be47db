//! The view's HTTP server over real sockets: routes, the live slices, the Host rule,
//! malformed and slow requests, idle connections, and stopping.

use std::io::{ErrorKind, Read, Write};
use std::net::{IpAddr, SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use waldo_view::{serve, Frame, Header, LiveSession, ServeOptions};

/// Send `raw` and read the whole answer: its code, head and body.
fn exchange(addr: SocketAddr, raw: &[u8]) -> (u16, String, Vec<u8>) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(raw).unwrap();
    let mut buf = Vec::new();
    if let Err(e) = s.read_to_end(&mut buf) {
        // A reset after the answer still leaves the answer read.
        assert!(e.kind() == ErrorKind::ConnectionReset && !buf.is_empty(), "{e}");
    }
    let split = buf.windows(4).position(|w| w == b"\r\n\r\n").expect("a response head");
    let head = String::from_utf8_lossy(&buf[..split]).to_string();
    let code = head.split_whitespace().nth(1).unwrap().parse().unwrap();
    (code, head, buf[split + 4..].to_vec())
}

fn get(addr: SocketAddr, method: &str, path: &str, host: &str) -> (u16, String, Vec<u8>) {
    exchange(addr, format!("{method} {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n").as_bytes())
}

fn code(addr: SocketAddr, raw: &str) -> u16 {
    exchange(addr, raw.as_bytes()).0
}

fn local_server(bind: [u8; 4]) -> waldo_view::ViewServer {
    serve(LiveSession::default(), &ServeOptions { bind: IpAddr::from(bind), port: 0 }).unwrap()
}

/// Whether the server closed `s` (end of stream or reset) before `s`'s read timeout,
/// having sent nothing.
fn closed_silently(s: &mut TcpStream) -> bool {
    let mut buf = Vec::new();
    match s.read_to_end(&mut buf) {
        Ok(_) => buf.is_empty(),
        Err(e) => e.kind() == ErrorKind::ConnectionReset && buf.is_empty(),
    }
}

#[test]
fn routes_slices_and_host_rule() {
    let live = LiveSession::new(Header { title: "live".into(), ..Header::default() });
    live.extend((0..3).map(|k| Frame::new(k as f64 * 0.01)));
    let server = serve(live.clone(), &ServeOptions { port: 0, ..ServeOptions::default() }).unwrap();
    let addr = server.addr();
    assert!(addr.ip().is_loopback(), "loopback by default");
    let host = format!("127.0.0.1:{}", addr.port());

    let (code, head, body) = get(addr, "GET", "/", &host);
    assert_eq!(code, 200);
    assert!(head.contains("text/html") && String::from_utf8_lossy(&body).contains("viewer.js"));
    let (code, _, body) = get(addr, "GET", "/three.module.js", &host);
    assert_eq!(code, 200);
    assert!(body.len() > 500_000 && String::from_utf8_lossy(&body[..300]).contains("three.js 0.187.0"));
    assert_eq!(get(addr, "GET", "/viewer.js", &host).0, 200);
    assert_eq!(get(addr, "GET", "/three-LICENSE.txt", &host).0, 200);
    assert_eq!(get(addr, "GET", "/nope", &host).0, 404);
    assert_eq!(get(addr, "POST", "/session.json", &host).0, 405);
    let (code, _, body) = get(addr, "HEAD", "/session.json", &host);
    assert_eq!((code, body.len()), (200, 0));

    let reads = live.reads();
    let (code, head, body) = get(addr, "GET", "/session.json", &format!("localhost:{}", addr.port()));
    assert_eq!(code, 200);
    assert!(head.contains("no-store"));
    assert!(live.reads() > reads);
    let v: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!((v["first"].as_u64(), v["total"].as_u64(), v["done"].as_bool()), (Some(0), Some(3), Some(false)));

    // New frames arrive; the page asks only for what it lacks.
    live.extend((3..5).map(|k| Frame::new(k as f64 * 0.01)));
    live.finish();
    let (_, _, body) = get(addr, "GET", "/session.json?since=3", &host);
    let v: serde_json::Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(v["frames"].as_array().unwrap().len(), 2);
    assert_eq!((v["first"].as_u64(), v["done"].as_bool()), (Some(3), Some(true)));

    // A page elsewhere that reaches us through a rebound DNS name is refused.
    assert_eq!(get(addr, "GET", "/session.json", &format!("evil.example:{}", addr.port())).0, 403);

    // Stopping also closes the connections still waiting for a request.
    let mut idle = TcpStream::connect(addr).unwrap();
    idle.set_read_timeout(Some(Duration::from_secs(1))).unwrap();
    std::thread::sleep(Duration::from_millis(50));
    server.stop();
    assert!(closed_silently(&mut idle), "an idle connection is closed by stop");
    assert!(TcpStream::connect_timeout(&addr, Duration::from_millis(300)).is_err(), "the server stopped listening");
}

#[test]
fn a_busy_port_is_a_clear_error() {
    let first = serve(LiveSession::default(), &ServeOptions { port: 0, ..ServeOptions::default() }).unwrap();
    let e = serve(LiveSession::default(), &ServeOptions { port: first.addr().port(), ..ServeOptions::default() })
        .err()
        .unwrap();
    assert!(e.to_string().contains(&format!("cannot listen on 127.0.0.1:{}", first.addr().port())), "{e}");
}

#[test]
fn the_host_rule_follows_the_bound_loopback_address() {
    let server = local_server([127, 0, 0, 2]);
    let addr = server.addr();
    let port = addr.port();
    // The printed address passes.
    let url = server.url();
    assert_eq!(url, format!("http://127.0.0.2:{port}/"));
    let printed = url.trim_start_matches("http://").trim_end_matches('/');
    assert_eq!(get(addr, "GET", "/session.json", printed).0, 200);
    for host in [
        format!("127.0.0.2:{port}"),
        "127.0.0.2".to_string(),
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        "LOCALHOST".to_string(),
        format!("[::1]:{port}"),
    ] {
        assert_eq!(get(addr, "GET", "/session.json", &host).0, 200, "{host}");
    }
    for host in [
        format!("evil.example:{port}"),
        format!("127.0.0.2:{}", port.wrapping_add(1)),
        format!("127.0.0.2.evil.example:{port}"),
        format!("10.0.0.1:{port}"),
        format!("localhost.evil.example:{port}"),
    ] {
        assert_eq!(get(addr, "GET", "/session.json", &host).0, 403, "{host}");
    }
    // HTTP/1.0 may omit Host, but then nothing names the server.
    assert_eq!(code(addr, "GET /session.json HTTP/1.0\r\n\r\n"), 403);
}

#[test]
fn malformed_heads_are_refused() {
    let server = local_server([127, 0, 0, 1]);
    let addr = server.addr();
    let host = format!("127.0.0.1:{}", addr.port());
    let twice = format!("GET /session.json HTTP/1.1\r\nHost: {host}\r\nHost: {host}\r\n\r\n");
    assert_eq!(code(addr, &twice), 400, "two Host headers, even equal");
    let twice = format!("GET /session.json HTTP/1.1\r\nHost: {host}\r\nhost: evil.example\r\n\r\n");
    assert_eq!(code(addr, &twice), 400, "two Host headers, the second foreign");
    assert_eq!(code(addr, "GET /session.json HTTP/1.1\r\nAccept: */*\r\n\r\n"), 400, "no Host on HTTP/1.1");
    assert_eq!(code(addr, "GET /session.json HTTP/1.1\r\nHost: [::1\r\n\r\n"), 400, "a Host that is not host[:port]");
    assert_eq!(code(addr, &format!("GET / HTTP/1.1\r\nHost : {host}\r\n\r\n")), 400, "a space before the colon");
    assert_eq!(code(addr, "\u{0}\u{1}\u{2}\r\n\r\n"), 400, "not a request line");
    assert_eq!(code(addr, &format!("GET / HTTP/9.9\r\nHost: {host}\r\n\r\n")), 400, "an unknown version");
    let long = format!("GET / HTTP/1.1\r\nHost: {host}\r\nX-Long: {}\r\n\r\n", "a".repeat(20_000));
    assert_eq!(code(addr, &long), 431, "an over-long head");
    assert_eq!(code(addr, &"a".repeat(20_000)), 431, "an over-long head that never ends");
    // Still serving.
    assert_eq!(get(addr, "GET", "/session.json", &host).0, 200);
}

#[test]
fn a_head_slower_than_the_timeout_is_dropped() {
    let server = local_server([127, 0, 0, 1]);
    let addr = server.addr();
    let mut s = TcpStream::connect(addr).unwrap();
    write!(s, "GET /session.json HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n", addr.port()).unwrap();
    // One header line every 200 ms, for up to 10 s: each read is quick, the head never ends.
    let mut trickle = s.try_clone().unwrap();
    let writer = std::thread::spawn(move || {
        for _ in 0..50 {
            std::thread::sleep(Duration::from_millis(200));
            if trickle.write_all(b"X-Slow: 1\r\n").is_err() {
                return;
            }
        }
    });
    // Well before the trickle would end, and well after the 2 s head timeout.
    s.set_read_timeout(Some(Duration::from_secs(6))).unwrap();
    assert!(closed_silently(&mut s), "the slow request is dropped without an answer");
    drop(s);
    writer.join().unwrap();
}

/// Connections that send nothing or part of a request, kept at `count` by replacing
/// one every few milliseconds (each lives well under the server's head timeout, so none
/// ever times out by itself).
struct IdleCrowd {
    stop: Arc<AtomicBool>,
    opened: Arc<AtomicUsize>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl IdleCrowd {
    fn start(addr: SocketAddr, count: usize) -> IdleCrowd {
        let (stop, opened) = (Arc::new(AtomicBool::new(false)), Arc::new(AtomicUsize::new(0)));
        let (stop2, opened2) = (stop.clone(), opened.clone());
        let thread = std::thread::spawn(move || {
            let partial = ["", "GET /session.js", "GET /session.json HTTP/1.1\r\nHost: 127.0.0.1\r\n"];
            let mut crowd: Vec<Option<TcpStream>> = (0..count).map(|_| None).collect();
            let mut k = 0;
            while !stop2.load(Ordering::SeqCst) {
                let slot = k % count;
                crowd[slot] = TcpStream::connect(addr).ok().map(|mut s| {
                    let _ = s.write_all(partial[k % partial.len()].as_bytes());
                    s
                });
                k += 1;
                opened2.store(k, Ordering::SeqCst);
                if k >= count {
                    std::thread::sleep(Duration::from_millis(5));
                }
            }
        });
        IdleCrowd { stop, opened, thread: Some(thread) }
    }
}

impl Drop for IdleCrowd {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[test]
fn idle_connections_do_not_keep_a_request_out() {
    let server = local_server([127, 0, 0, 1]);
    let addr = server.addr();
    let host = format!("127.0.0.1:{}", addr.port());
    let crowd = IdleCrowd::start(addr, 300);
    let deadline = Instant::now() + Duration::from_secs(20);
    while crowd.opened.load(Ordering::SeqCst) < 400 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(crowd.opened.load(Ordering::SeqCst) >= 400, "the crowd is up and being renewed");
    for _ in 0..5 {
        let asked = Instant::now();
        let (code, _, body) = get(addr, "GET", "/session.json", &host);
        let took = asked.elapsed();
        assert_eq!(code, 200, "a complete request is served beside 300 idle connections");
        assert!(serde_json::from_slice::<serde_json::Value>(&body).is_ok());
        assert!(took < Duration::from_secs(2), "served within 2 s (took {took:?})");
    }
    drop(crowd);
}
