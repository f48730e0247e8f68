//! `report.html` in a real browser: headless Chromium driven by
//! `chromedriver` over WebDriver (HTTP + JSON). The page must load from
//! `file://` without console errors, and moving the time scrubber with the
//! keyboard and with the mouse must change the drawn frame and the shown
//! time. A screenshot is saved under the test's target folder.
//!
//! Without Chromium the test is skipped with a printed reason, unless `CI`
//! is set (`.ci/run` installs `chromium` and `chromium-driver`).

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

/// Kills the driver (and with it its browser) when dropped.
struct Driver {
    child: Child,
    base: String,
    agent: ureq::Agent,
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Driver {
    fn start() -> Driver {
        // a free port: bind to 0, read it, let it go
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let child = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(Duration::from_secs(60)))
            .build()
            .into();
        let d = Driver {
            child,
            base: format!("http://127.0.0.1:{port}"),
            agent,
        };
        let start = Instant::now();
        loop {
            let ready = d
                .agent
                .get(format!("{}/status", d.base))
                .call()
                .ok()
                .and_then(|mut r| r.body_mut().read_to_string().ok())
                .and_then(|t| serde_json::from_str::<Value>(&t).ok())
                .is_some_and(|v| v["value"]["ready"] == true);
            if ready {
                return d;
            }
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "chromedriver did not get ready within 30 s"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn read(mut r: ureq::http::Response<ureq::Body>) -> Value {
        let status = r.status();
        let text = r
            .body_mut()
            .with_config()
            .limit(64 << 20)
            .read_to_string()
            .unwrap();
        let v: Value = serde_json::from_str(&text).unwrap_or(Value::Null);
        assert!(status.is_success(), "WebDriver answered {status}: {text}");
        v["value"].clone()
    }

    fn post(&self, path: &str, body: Value) -> Value {
        let r = self
            .agent
            .post(format!("{}{path}", self.base))
            .header("Content-Type", "application/json")
            .send(body.to_string().as_str())
            .unwrap();
        Self::read(r)
    }

    fn get(&self, path: &str) -> Value {
        Self::read(
            self.agent
                .get(format!("{}{path}", self.base))
                .call()
                .unwrap(),
        )
    }

    fn delete(&self, path: &str) {
        let _ = self.agent.delete(format!("{}{path}", self.base)).call();
    }
}

/// A WebDriver session in headless Chromium with a fresh profile.
struct Session<'a> {
    d: &'a Driver,
    id: String,
}

impl Drop for Session<'_> {
    fn drop(&mut self) {
        self.d.delete(&format!("/session/{}", self.id));
    }
}

impl Session<'_> {
    fn open<'a>(d: &'a Driver, profile: &Path) -> Session<'a> {
        let args = [
            "--headless".to_string(),
            "--no-sandbox".into(),
            "--disable-gpu".into(),
            "--disable-quic".into(),
            "--no-first-run".into(),
            "--disable-background-networking".into(),
            "--disable-component-update".into(),
            "--disable-sync".into(),
            "--window-size=1400,1100".into(),
            format!("--user-data-dir={}", profile.display()),
        ];
        let v = d.post(
            "/session",
            json!({"capabilities": {"alwaysMatch": {
                "browserName": "chrome",
                "goog:chromeOptions": {"binary": CHROMIUM, "args": args},
                "goog:loggingPrefs": {"browser": "ALL"}
            }}}),
        );
        Session {
            d,
            id: v["sessionId"].as_str().unwrap().to_string(),
        }
    }

    fn path(&self, rest: &str) -> String {
        format!("/session/{}{rest}", self.id)
    }

    fn element(&self, css: &str) -> String {
        let v = self.d.post(
            &self.path("/element"),
            json!({"using": "css selector", "value": css}),
        );
        v.as_object()
            .and_then(|o| o.values().next())
            .and_then(Value::as_str)
            .unwrap_or_else(|| panic!("no element {css}: {v}"))
            .to_string()
    }

    fn text(&self, css: &str) -> String {
        let e = self.element(css);
        self.d
            .get(&self.path(&format!("/element/{e}/text")))
            .as_str()
            .unwrap_or("")
            .to_string()
    }

    fn attribute(&self, css: &str, name: &str) -> String {
        let e = self.element(css);
        self.d
            .get(&self.path(&format!("/element/{e}/attribute/{name}")))
            .as_str()
            .unwrap_or("")
            .to_string()
    }

    fn script(&self, js: &str) -> Value {
        self.d.post(
            &self.path("/execute/sync"),
            json!({"script": js, "args": []}),
        )
    }

    /// Browser console entries at level SEVERE (errors).
    fn console_errors(&self) -> Vec<String> {
        let logs = self
            .d
            .post(&self.path("/se/log"), json!({"type": "browser"}));
        logs.as_array()
            .into_iter()
            .flatten()
            .filter(|e| e["level"] == "SEVERE")
            .map(|e| e["message"].as_str().unwrap_or("").to_string())
            .collect()
    }
}

/// Standard base64 (with padding), as WebDriver returns screenshots.
fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => u32::from(c - b'A'),
            b'a'..=b'z' => u32::from(c - b'a') + 26,
            b'0'..=b'9' => u32::from(c - b'0') + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {c}"),
        }
    };
    let bytes: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let mut out = Vec::with_capacity(bytes.len() / 4 * 3);
    for chunk in bytes.chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let mut n = 0u32;
        for &c in chunk {
            n = (n << 6) | if c == b'=' { 0 } else { val(c) };
        }
        let b = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&b[..3 - pad]);
    }
    out
}

#[test]
fn base64_round_trip_of_known_text() {
    assert_eq!(base64_decode("TWFu"), b"Man");
    assert_eq!(base64_decode("TWE="), b"Ma");
    assert_eq!(base64_decode("TQ=="), b"M");
}

/// Is a browser here to test with? In CI it must be.
#[allow(clippy::print_stderr)] // the reason for a skip is printed
fn browser_available() -> bool {
    let have = Path::new(CHROMIUM).is_file() && Path::new(CHROMEDRIVER).is_file();
    if !have {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set but {CHROMIUM} or {CHROMEDRIVER} is missing (.ci/run installs them)"
        );
        eprintln!(
            "skipped: {CHROMIUM} and {CHROMEDRIVER} are needed \
             (apt-get install chromium chromium-driver)"
        );
    }
    have
}

#[test]
fn report_plays_and_scrubs_in_headless_chromium() {
    if !browser_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("four_bar");
    // Past the snap-through near t ≈ 0.95 s.
    let mech = Path::new(env!("CARGO_MANIFEST_DIR")).join("mechanisms/four_bar.mech");
    let o = Command::new(env!("CARGO_BIN_EXE_cmech"))
        .arg("run")
        .arg(&mech)
        .args(["--duration", "1.2", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let page = out.join("report.html");
    let url = format!("file://{}", page.canonicalize().unwrap().display());

    let driver = Driver::start();
    let profile = tempfile::tempdir().unwrap();
    let s = Session::open(&driver, profile.path());
    s.d.post(&s.path("/url"), json!({ "url": url }));

    // Rendered: the title, the source, the plots, a drawn first frame.
    let h1 = s.text("h1");
    assert!(h1.contains("four-bar"), "{h1}");
    assert!(s.text("#source").ends_with("four_bar.mech"));
    let figures = s.script("return document.querySelectorAll('figure svg').length;");
    assert!(figures.as_u64().unwrap() >= 3, "{figures}");
    let n = s.script(
        "return JSON.parse(document.getElementById('animation-data').textContent).times.length;",
    );
    let n = n.as_u64().unwrap();
    assert!(n > 50, "{n} frames");
    assert_eq!(s.attribute("#scrub", "max"), (n - 1).to_string());
    let t_first = s.text("#time");
    assert_eq!(t_first, "t = 0 s");
    // the coupler, a flexible link: many points
    let coupler = "#stage polyline.link[data-link='1']";
    let pts_first = s.attribute(coupler, "points");
    assert!(pts_first.split(' ').count() > 10, "{pts_first}");

    // Keyboard: End moves the range input to its last frame.
    let scrub = s.element("#scrub");
    s.d.post(
        &s.path(&format!("/element/{scrub}/value")),
        json!({"text": "\u{E010}"}),
    );
    let t_end = s.text("#time");
    assert_eq!(t_end, "t = 1.2 s", "after End");
    assert_eq!(s.text("#frame"), format!("frame {n} of {n}"));
    let pts_end = s.attribute(coupler, "points");
    assert_ne!(pts_end, pts_first, "the frame changed");

    // Mouse: a click 80 % along the slider shows a frame near t = 0.96 s,
    // the four-bar's snap-through.
    let rect = s.d.get(&s.path(&format!("/element/{scrub}/rect")));
    let w = rect["width"].as_f64().unwrap();
    // (the motion section is at the top of the page: not scrolled)
    let x = (rect["x"].as_f64().unwrap() + 0.8 * w).round() as i64;
    let y = (rect["y"].as_f64().unwrap() + rect["height"].as_f64().unwrap() / 2.0).round() as i64;
    s.d.post(
        &s.path("/actions"),
        json!({"actions": [{"type": "pointer", "id": "mouse",
        "parameters": {"pointerType": "mouse"},
        "actions": [
            {"type": "pointerMove", "origin": "viewport", "x": x, "y": y},
            {"type": "pointerDown", "button": 0},
            {"type": "pointerUp", "button": 0}
        ]}]}),
    );
    let t_mid = s.text("#time");
    let t: f64 = t_mid
        .trim_start_matches("t = ")
        .trim_end_matches(" s")
        .parse()
        .unwrap_or_else(|_| panic!("{t_mid}"));
    // the click lands at 80 % of the track (the thumb's width aside: ±5 %)
    assert!((t - 0.96).abs() < 0.06, "{t_mid}");
    let pts_mid = s.attribute(coupler, "points");
    assert_ne!(pts_mid, pts_end);
    // the probe values and the energy balance beside it
    assert!(s.text("#values").contains("mid.deflection [m]"));
    assert!(s
        .text("#balance")
        .starts_with("energy balance K + V − W + D = "));

    // A screenshot at the snap-through.
    let png = base64_decode(s.d.get(&s.path("/screenshot")).as_str().unwrap());
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let shot = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report_four_bar.png");
    std::fs::write(&shot, &png).unwrap();

    // Play, then pause: time moves on by itself.
    s.script("document.getElementById('play').click();");
    std::thread::sleep(Duration::from_millis(600));
    s.script("document.getElementById('play').click();");
    assert_ne!(s.text("#time"), t_mid, "playing advanced the time");

    let errors = s.console_errors();
    assert!(errors.is_empty(), "console errors: {errors:?}");
}
