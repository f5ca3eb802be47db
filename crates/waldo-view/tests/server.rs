//! The view's HTTP server over real sockets: routes, the live slices, the loopback Host
//! rule, and stopping.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

use waldo_view::{serve, Frame, Header, LiveSession, ServeOptions};

fn get(addr: std::net::SocketAddr, method: &str, path: &str, host: &str) -> (u16, String, Vec<u8>) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(s, "{method} {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n").unwrap();
    let mut buf = Vec::new();
    s.read_to_end(&mut buf).unwrap();
    let split = buf.windows(4).position(|w| w == b"\r\n\r\n").expect("a response head");
    let head = String::from_utf8_lossy(&buf[..split]).to_string();
    let code = head.split_whitespace().nth(1).unwrap().parse().unwrap();
    (code, head, buf[split + 4..].to_vec())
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

    server.stop();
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
