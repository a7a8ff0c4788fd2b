//! `peristalsis serve` end to end: the binary prints its loopback URL, answers `POST /api/run`
//! with the bytes `peristalsis run --format json` prints for the same scenario, and stops
//! cleanly (status 0) on SIGINT, as on Ctrl-C.

use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn serve_prints_its_url_answers_as_run_and_stops_on_ctrl_c() {
    let bin = env!("CARGO_BIN_EXE_peristalsis");
    let mut child = Command::new(bin)
        .args(["serve", "--port", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://127.0.0.1:"))
        .unwrap_or_else(|| panic!("no loopback URL in {line:?}"));
    let addr = url.trim_start_matches("http://").trim_end_matches('/');

    let body = r#"{"command": "gait", "segments": 15, "length": 1, "p": 100, "w": 1}"#;
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    write!(
        s,
        "POST /api/run HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut answer = String::new();
    s.read_to_string(&mut answer).unwrap();
    let (head, json) = answer.split_once("\r\n\r\n").unwrap();
    assert!(head.starts_with("HTTP/1.1 200"), "{head}");

    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("g.toml");
    std::fs::write(
        &file,
        "command = \"gait\"\nsegments = 15\nlength = 1\np = 100\nw = 1\n",
    )
    .unwrap();
    let run = Command::new(bin)
        .args(["run", file.to_str().unwrap(), "--format", "json"])
        .output()
        .unwrap();
    assert!(run.status.success());
    assert_eq!(json.as_bytes(), run.stdout.as_slice());

    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let t0 = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "serve did not stop on SIGINT"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{status}");
}
