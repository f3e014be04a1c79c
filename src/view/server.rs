//! The HTTP server of `cylstereo view`: GET/HEAD of the embedded page, `/api/outputs` and
//! `/out/PATH` (see [`super`]). Requests whose `Host` is not this server's own address (or
//! `localhost`) are refused while it listens on loopback, so a web page elsewhere cannot reach
//! it through DNS rebinding.

use super::ViewError;
use super::assets::{find, mime_of};
use super::resolve::{Refusal, resolve, resolve_decoded};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{IpAddr, SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// Largest request head (request line and headers) read, in bytes.
const MAX_HEAD: usize = 16 * 1024;

/// Whether `host` is a loopback address or `localhost`.
pub fn is_loopback_host(host: &str) -> bool {
    host.eq_ignore_ascii_case("localhost") || host.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

/// A bound viewer server of one output folder.
#[derive(Debug)]
pub struct ViewServer {
    listener: TcpListener,
    root: Arc<PathBuf>,
}

impl ViewServer {
    /// Binds `host:port` (port 0: any free port) to serve `folder`.
    pub fn bind(folder: &Path, host: IpAddr, port: u16) -> Result<Self, ViewError> {
        if !folder.is_dir() {
            return Err(ViewError::NotAFolder { path: folder.to_owned() });
        }
        let root = folder
            .canonicalize()
            .map_err(|source| ViewError::Io { what: format!("{}: cannot open", folder.display()), source })?;
        let addr = SocketAddr::new(host, port);
        let listener = TcpListener::bind(addr).map_err(|source| ViewError::Bind { addr: addr.to_string(), source })?;
        Ok(Self { listener, root: Arc::new(root) })
    }

    /// The address it listens on (with the real port when bound to port 0).
    pub fn local_addr(&self) -> Result<SocketAddr, ViewError> {
        self.listener.local_addr().map_err(|source| ViewError::Io { what: "listener address".into(), source })
    }

    /// Serves until `stop` is set (checked every 25 ms), one thread per connection.
    pub fn serve(&self, stop: &AtomicBool) -> Result<(), ViewError> {
        fn io(what: &'static str) -> impl Fn(std::io::Error) -> ViewError {
            move |source| ViewError::Io { what: what.to_owned(), source }
        }
        self.listener.set_nonblocking(true).map_err(io("listener"))?;
        let local = self.local_addr()?;
        while !stop.load(Ordering::SeqCst) {
            match self.listener.accept() {
                Ok((stream, _)) => {
                    let root = Arc::clone(&self.root);
                    std::thread::spawn(move || {
                        // A client that disconnects mid-answer is not an error of the server.
                        let _ = handle(stream, &root, local);
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => std::thread::sleep(Duration::from_millis(25)),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(io("accept")(e)),
            }
        }
        Ok(())
    }
}

struct Response {
    status: &'static str,
    mime: &'static str,
    body: Vec<u8>,
}

impl Response {
    fn text(status: &'static str, msg: &str) -> Self {
        Self { status, mime: "text/plain; charset=utf-8", body: format!("{msg}\n").into_bytes() }
    }
}

fn handle(stream: TcpStream, root: &Path, local: SocketAddr) -> std::io::Result<()> {
    stream.set_nonblocking(false)?;
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut head = Vec::new();
    let (mut request_line, mut host) = (String::new(), None);
    loop {
        let mut line = String::new();
        if reader.by_ref().take((MAX_HEAD - head.len()) as u64).read_line(&mut line)? == 0 {
            break;
        }
        head.extend_from_slice(line.as_bytes());
        let l = line.trim_end();
        if l.is_empty() {
            break;
        }
        if request_line.is_empty() {
            request_line = l.to_owned();
        } else if let Some((k, v)) = l.split_once(':')
            && k.eq_ignore_ascii_case("host")
        {
            host = Some(v.trim().to_owned());
        }
        if head.len() >= MAX_HEAD {
            return answer(stream, false, Response::text("431 Request Header Fields Too Large", "request too large"));
        }
    }
    let mut parts = request_line.split(' ');
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    let head_only = method == "HEAD";
    let response = if method != "GET" && !head_only {
        Response::text("405 Method Not Allowed", "only GET and HEAD")
    } else if local.ip().is_loopback() && !host.as_deref().is_some_and(|h| host_is_ours(h, local)) {
        Response::text("403 Forbidden", "unexpected Host header")
    } else {
        route(target, root)
    };
    answer(stream, head_only, response)
}

/// `Host: 127.0.0.1:PORT`, `[::1]:PORT` or `localhost:PORT` with our port.
fn host_is_ours(host: &str, local: SocketAddr) -> bool {
    let (name, port) = match host.rsplit_once(':') {
        Some((n, p)) if !n.ends_with(']') || n.starts_with('[') => (n, p.parse::<u16>().ok()),
        _ => (host, Some(80)),
    };
    port == Some(local.port()) && is_loopback_host(name.trim_start_matches('[').trim_end_matches(']'))
}

fn route(target: &str, root: &Path) -> Response {
    let path = target.split(['?', '#']).next().unwrap_or("");
    if path == "/api/outputs" {
        return outputs_json(root);
    }
    if let Some(rel) = path.strip_prefix("/out/") {
        return match resolve(root, rel) {
            Ok(file) => match std::fs::read(&file) {
                Ok(body) => Response { status: "200 OK", mime: mime_of(rel), body },
                Err(_) => Response::text("404 Not Found", "cannot read the file"),
            },
            Err(Refusal::Forbidden) => Response::text("403 Forbidden", "outside the output folder"),
            Err(Refusal::NotFound) => Response::text("404 Not Found", "no such file in the output folder"),
        };
    }
    match find(path) {
        Some(a) => Response { status: "200 OK", mime: a.mime, body: a.bytes.to_vec() },
        None => Response::text("404 Not Found", "not found"),
    }
}

/// `{"folder": NAME, "files": [regular files at the folder's top level, sorted]}`; symlinks
/// that lead out of the folder are left out.
fn outputs_json(root: &Path) -> Response {
    let mut files: Vec<String> = std::fs::read_dir(root)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| resolve_decoded(root, n).is_ok())
        .collect();
    files.sort();
    let folder = root.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let body = serde_json::json!({ "folder": folder, "files": files }).to_string().into_bytes();
    Response { status: "200 OK", mime: "application/json", body }
}

fn answer(mut stream: TcpStream, head_only: bool, r: Response) -> std::io::Result<()> {
    let header = format!(
        "HTTP/1.1 {}\r\nContent-Type: {}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        r.status,
        r.mime,
        r.body.len()
    );
    stream.write_all(header.as_bytes())?;
    if !head_only {
        stream.write_all(&r.body)?;
    }
    stream.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(addr: SocketAddr, target: &str, host: &str) -> (String, Vec<u8>) {
        let mut s = TcpStream::connect(addr).unwrap();
        write!(s, "GET {target} HTTP/1.1\r\nHost: {host}\r\n\r\n").unwrap();
        let mut buf = Vec::new();
        s.read_to_end(&mut buf).unwrap();
        let split = buf.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
        let head = String::from_utf8(buf[..split].to_vec()).unwrap();
        (head.lines().next().unwrap().to_owned(), buf[split + 4..].to_vec())
    }

    #[test]
    fn serves_the_page_the_listing_and_files_and_refuses_the_rest() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("left.png"), b"PNGDATA").unwrap();
        std::fs::write(out.join("a%20b.png"), b"PERCENT").unwrap();
        std::fs::write(tmp.path().join("secret.txt"), b"secret").unwrap();
        let server = ViewServer::bind(&out, IpAddr::from([127, 0, 0, 1]), 0).unwrap();
        let addr = server.local_addr().unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let t = {
            let stop = Arc::clone(&stop);
            std::thread::spawn(move || server.serve(&stop))
        };
        let host = addr.to_string();
        let (status, body) = get(addr, "/", &host);
        assert_eq!(status, "HTTP/1.1 200 OK");
        assert!(String::from_utf8(body).unwrap().contains("<html"));
        let (status, body) = get(addr, "/api/outputs", &format!("localhost:{}", addr.port()));
        assert_eq!(status, "HTTP/1.1 200 OK");
        let v: serde_json::Value = serde_json::from_slice(&body).unwrap();
        // Listed by their real names; fetched percent-encoded, as the page does.
        assert_eq!(v["files"], serde_json::json!(["a%20b.png", "left.png"]));
        assert_eq!(get(addr, "/out/left.png", &host).1, b"PNGDATA");
        assert_eq!(get(addr, "/out/a%2520b.png", &host).1, b"PERCENT");
        assert!(get(addr, "/out/../secret.txt", &host).0.contains("403"));
        assert!(get(addr, "/out/%2E%2E/secret.txt", &host).0.contains("403"));
        assert!(get(addr, "/out/missing.png", &host).0.contains("404"));
        // DNS rebinding: a foreign Host is refused.
        assert!(get(addr, "/out/left.png", "evil.example:80").0.contains("403"));
        stop.store(true, Ordering::SeqCst);
        t.join().unwrap().unwrap();
    }

    #[test]
    fn a_missing_folder_is_an_error_naming_it() {
        let err = ViewServer::bind(Path::new("/nonexistent-cylstereo"), IpAddr::from([127, 0, 0, 1]), 0).unwrap_err();
        assert!(err.to_string().contains("/nonexistent-cylstereo: not a folder"), "{err}");
    }

    #[test]
    fn hosts() {
        let local: SocketAddr = "127.0.0.1:8123".parse().unwrap();
        assert!(host_is_ours("127.0.0.1:8123", local));
        assert!(host_is_ours("localhost:8123", local));
        assert!(host_is_ours("[::1]:8123", local));
        assert!(!host_is_ours("127.0.0.1:8124", local));
        assert!(!host_is_ours("example.com:8123", local));
        assert!(is_loopback_host("::1") && !is_loopback_host("0.0.0.0"));
    }
}
