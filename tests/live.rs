//! `kuchipaku live` end to end: a file fed as if live gives the offline track frame for frame,
//! reaches a VMC receiver message by message, and bad devices, hosts and ports fail cleanly.
//! (Capture from a real sound card cannot run here; `live_capture.rs` drives the capture code
//! through ALSA's file plugin instead.)

use kuchipaku::analysis::Track;
use kuchipaku::live::FrameLine;
use rosc::{OscPacket, OscType};
use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kuchipaku"))
}

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/sample")
        .join(name)
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("the kuchipaku binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts a clean failure: exit code 2, one line containing `what`, no panic.
fn assert_clean_failure(o: &Output, what: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code, stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert!(err.contains(what), "message says {what}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
}

fn lines(o: &Output) -> Vec<FrameLine> {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect()
}

/// The offline track of `audio` with the streaming-equivalent options.
fn offline(audio: &Path, fps: &str, extra: &[&std::ffi::OsStr], dir: &Path) -> Track {
    let out = dir.join(format!("offline_{fps}.json"));
    let o = run(bin()
        .arg("analyze")
        .arg(audio)
        .args([
            "--no-phone-loop",
            "--lead-ms",
            "0",
            "--keep-level",
            "--fps",
            fps,
        ])
        .args(extra)
        .arg("-o")
        .arg(&out));
    assert!(o.status.success(), "{}", stderr(&o));
    Track::from_json(&std::fs::read_to_string(&out).expect("track")).expect("a track")
}

fn assert_same(live: &[FrameLine], track: &Track) {
    assert_eq!(live.len(), track.len(), "frames");
    let mut worst = 0f32;
    for (n, (l, w)) in live.iter().zip(&track.weights).enumerate() {
        assert_eq!(l.frame, n);
        assert!((l.time - track.time(n)).abs() < 1e-9, "frame {n} time");
        for (a, b) in l.weights().iter().zip(w) {
            worst = worst.max((a - b).abs());
        }
        assert!((l.loudness_db - track.loudness_db[n]).abs() <= 1e-4);
    }
    assert!(worst <= 1e-6, "largest difference {worst}");
    // Not a silent track: the sample opens the mouth and closes it.
    let open = track
        .weights
        .iter()
        .filter(|w| w[..5].iter().copied().fold(0.0, f32::max) > 0.5)
        .count();
    assert!(open > track.len() / 5, "{open} open frames");
}

#[test]
fn file_as_live_equals_the_offline_track() {
    let dir = tempfile::tempdir().expect("tempdir");
    let wav = sample("spk1_s01.wav");
    let o = run(bin()
        .arg("live")
        .arg("--input")
        .arg(&wav)
        .args(["--fast", "--fps", "60"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let live = lines(&o);
    assert_same(&live, &offline(&wav, "60", &[], dir.path()));
    // Without --keep-level the offline analysis first brings the file to a standard level,
    // which a live take cannot: the README's "differ by up to 0.87".
    let out = dir.path().join("levelled.json");
    let o = run(bin()
        .arg("analyze")
        .arg(&wav)
        .args(["--no-phone-loop", "--lead-ms", "0", "--fps", "60", "-o"])
        .arg(&out));
    assert!(o.status.success(), "{}", stderr(&o));
    let levelled = Track::from_json(&std::fs::read_to_string(&out).expect("track")).expect("track");
    let worst = live
        .iter()
        .zip(&levelled.weights)
        .flat_map(|(l, w)| {
            l.weights()
                .into_iter()
                .zip(w.iter())
                .map(|(a, b)| (a - b).abs())
        })
        .fold(0f32, f32::max);
    assert!(
        (0.8..0.95).contains(&worst),
        "levelled track differs by {worst}"
    );
}

#[test]
fn file_as_live_with_a_calibration_at_30_fps_and_another_block_size() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cal = dir.path().join("speaker.json");
    let mut c = bin();
    c.arg("calibrate");
    for v in ["a", "i", "u", "e", "o"] {
        c.arg(format!("--{v}"))
            .arg(sample(&format!("calib/spk1_vowel_{v}.wav")));
    }
    let o = run(c.arg("-o").arg(&cal));
    assert!(o.status.success(), "{}", stderr(&o));
    let wav = sample("spk1_s05.wav");
    let o = run(bin()
        .arg("live")
        .arg("--input")
        .arg(&wav)
        .args([
            "--fast",
            "--fps",
            "30",
            "--buffer-ms",
            "23",
            "--calibration",
        ])
        .arg(&cal));
    assert!(o.status.success(), "{}", stderr(&o));
    let track = offline(
        &wav,
        "30",
        &["--calibration".as_ref(), cal.as_os_str()],
        dir.path(),
    );
    assert_same(&lines(&o), &track);
}

/// Collects datagrams until the sender has been quiet for a while.
fn receive_all(socket: &UdpSocket) -> Vec<OscPacket> {
    socket
        .set_read_timeout(Some(Duration::from_millis(1500)))
        .expect("timeout");
    let mut out = Vec::new();
    let mut buf = [0u8; 1536];
    while let Ok(n) = socket.recv(&mut buf) {
        let (rest, p) = rosc::decoder::decode_udp(&buf[..n]).expect("an OSC packet");
        assert!(rest.is_empty(), "one packet per datagram");
        out.push(p);
    }
    out
}

/// Paced at real time, as from a microphone: with `--fast` the whole take leaves in a few
/// milliseconds, faster than a loopback socket's receive buffer can hold, and UDP drops what
/// does not fit (the other tests use `--fast` where a lost datagram does not matter).
#[test]
fn vmc_loopback_message_by_message() {
    let listener = UdpSocket::bind("127.0.0.1:0").expect("a free port");
    let port = listener.local_addr().expect("address").port();
    let wav = sample("spk1_s05.wav");
    let target = format!("127.0.0.1:{port}");
    let rx = std::thread::spawn(move || receive_all(&listener));
    let o = run(bin()
        .arg("live")
        .arg("--input")
        .arg(&wav)
        .args(["--json", "--vmc", &target]));
    assert!(o.status.success(), "{}", stderr(&o));
    let frames = lines(&o);
    assert_eq!(frames.len(), 383, "3.83 s at 100 fps");
    let packets = rx.join().expect("receiver");
    let names = ["aa", "ih", "ou", "ee", "oh"];
    assert_eq!(packets.len(), frames.len() * (names.len() + 1), "datagrams");
    for (n, (group, line)) in packets.chunks(names.len() + 1).zip(&frames).enumerate() {
        let want = line.weights();
        for (k, p) in group.iter().enumerate() {
            let OscPacket::Message(m) = p else {
                panic!("frame {n}: a bundle")
            };
            if k == names.len() {
                assert_eq!(m.addr, "/VMC/Ext/Blend/Apply", "frame {n} ends with Apply");
                assert!(m.args.is_empty());
                continue;
            }
            assert_eq!(m.addr, "/VMC/Ext/Blend/Val", "frame {n} message {k}");
            let [OscType::String(name), OscType::Float(v)] = m.args.as_slice() else {
                panic!("frame {n}: arguments {:?}", m.args)
            };
            assert_eq!(name, names[k]);
            assert!((0.0..=1.0).contains(v), "frame {n} {name} = {v}");
            assert_eq!(*v, want[k], "frame {n} {name}: the JSON line's value");
        }
    }
}

#[test]
fn vmc_names_and_mapping_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let map = dir.path().join("map.json");
    std::fs::write(&map, r#"{"m_b_p": "mouthClose", "a": "jawOpen"}"#).expect("write");
    for (args, want) in [
        (vec!["--vmc-names", "vrm0"], vec!["A", "I", "U", "E", "O"]),
        (
            vec!["--vmc-map", map.to_str().expect("utf-8")],
            vec!["jawOpen", "mouthClose"],
        ),
    ] {
        let listener = UdpSocket::bind("127.0.0.1:0").expect("a free port");
        let target = format!("127.0.0.1:{}", listener.local_addr().expect("addr").port());
        let rx = std::thread::spawn(move || receive_all(&listener));
        let o = run(bin()
            .arg("live")
            .arg("--input")
            .arg(sample("spk1_s05.wav"))
            .args(["--fast", "--fps", "10", "--vmc", &target])
            .args(&args));
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(o.stdout.is_empty(), "no JSON lines without --json");
        let packets = rx.join().expect("receiver");
        let got: Vec<String> = packets
            .iter()
            .take(want.len())
            .map(|p| match p {
                OscPacket::Message(m) => match m.args.first() {
                    Some(OscType::String(s)) => s.clone(),
                    _ => String::new(),
                },
                OscPacket::Bundle(_) => String::new(),
            })
            .collect();
        assert_eq!(got, want, "{args:?}");
    }
    std::fs::write(&map, r#"{"x": "jawOpen"}"#).expect("write");
    let o = run(bin()
        .arg("live")
        .arg("--input")
        .arg(sample("spk1_s05.wav"))
        .args(["--fast", "--vmc", "127.0.0.1:39539", "--vmc-map"])
        .arg(&map));
    assert_clean_failure(&o, "unknown shape `x`");
    assert!(stderr(&o).contains("map.json"));
}

#[test]
fn vmc_target_that_does_not_resolve_or_answer() {
    let o = run(bin()
        .arg("live")
        .arg("--input")
        .arg(sample("spk1_s05.wav"))
        .args(["--fast", "--vmc", "no-such-host.invalid:39539"]));
    assert_clean_failure(&o, "no-such-host.invalid:39539: the host does not resolve");
    let o = run(bin()
        .arg("live")
        .arg("--input")
        .arg(sample("spk1_s05.wav"))
        .args(["--fast", "--vmc", "127.0.0.1"]));
    assert_clean_failure(&o, "not HOST:PORT");
    // A port nobody listens on: the loopback answers "port unreachable" and the send fails.
    let port = UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .expect("a free port")
        .port();
    let o = run(bin()
        .arg("live")
        .arg("--input")
        .arg(sample("spk1_s05.wav"))
        .args(["--fast", "--vmc", &format!("127.0.0.1:{port}")]));
    assert_clean_failure(&o, "nothing listens on that port");
}

#[test]
fn vmc_bind_to_a_port_in_use() {
    let taken = UdpSocket::bind("127.0.0.1:0").expect("a free port");
    let addr = taken.local_addr().expect("addr").to_string();
    let o = run(bin()
        .arg("live")
        .arg("--input")
        .arg(sample("spk1_s05.wav"))
        .args(["--fast", "--vmc", "127.0.0.1:39539", "--vmc-bind", &addr]));
    assert_clean_failure(&o, &format!("cannot send from {addr}"));
}

#[test]
fn no_such_capture_device() {
    let o = run(bin()
        .arg("live")
        .args(["--device", "kuchipaku_no_such_pcm", "--seconds", "0.1"]));
    let err = stderr(&o);
    // Without libasound (a bare CI image) the library is what is missing.
    let what = if err.contains("libasound.so.2 could not be loaded") {
        "libasound.so.2"
    } else {
        "ALSA capture device \"kuchipaku_no_such_pcm\" could not be opened"
    };
    assert_clean_failure(&o, what);
}

#[test]
fn bad_live_options_and_input() {
    let o = run(bin().args(["live", "--input", "no_such.wav", "--fast"]));
    assert_clean_failure(&o, "no_such.wav");
    let o = run(bin()
        .arg("live")
        .arg("--input")
        .arg(sample("spk1_s05.wav"))
        .args(["--fps", "0"]));
    assert_clean_failure(&o, "--fps 0");
    let o = run(bin().args(["live", "--rate", "50"]));
    assert_clean_failure(&o, "--rate 50");
}
