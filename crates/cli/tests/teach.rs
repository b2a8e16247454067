use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Command, Stdio};

use crate::{teachbots, temp_dir};

#[test]
fn bad_flags_are_refused_with_their_exit_codes() {
    // A speed out of range is a usage error that says the range.
    let o = teachbots(&["teach", "--speed", "9", "--port", "0"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--speed: `9`") && err.contains("at most 4"),
        "{err}"
    );
    // --resume needs --session: a usage error
    assert_eq!(teachbots(&["teach", "--resume"]).status.code(), Some(2));
    let dir = temp_dir("teach-noresume");
    let o = teachbots(&[
        "teach",
        "--port",
        "0",
        "--resume",
        "--session",
        dir.join("none").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no teaching session here"));
}

#[test]
fn teach_serves_the_page_and_sigterm_saves_a_table_that_export_reads() {
    let dir = temp_dir("teach");
    let session = dir.join("lesson");
    let mut child = Command::new(env!("CARGO_BIN_EXE_teachbots"))
        .args([
            "teach",
            "--port",
            "0",
            "--session",
            session.to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let url = loop {
        let mut l = String::new();
        if out.read_line(&mut l).unwrap() == 0 {
            let _ = child.kill();
            panic!("teach ended before printing its URL");
        }
        if let Some(u) = l.trim().strip_prefix("teach at ") {
            break u.to_owned();
        }
    };
    assert!(url.starts_with("http://127.0.0.1:"), "{url}");
    let hostport = url
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_owned();
    let mut s = std::net::TcpStream::connect(&hostport).unwrap();
    write!(
        s,
        "GET / HTTP/1.1\r\nHost: {hostport}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut page = String::new();
    s.read_to_string(&mut page).unwrap();
    assert!(page.starts_with("HTTP/1.1 200"), "{page}");
    assert!(page.contains("teach the chaser"));
    std::thread::sleep(std::time::Duration::from_millis(700));
    let st = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    assert!(child.wait().unwrap().success());
    let learned = session.join("learned.json");
    let o = teachbots(&["export", "--format", "c", learned.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("teachbots_follow_q[9][4]"));
    assert!(session.join("log.jsonl").metadata().unwrap().len() > 0);
}
