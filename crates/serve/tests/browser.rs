//! The page in Debian's Chromium, driven through ChromeDriver (WebDriver, fantoccini): a URL
//! state loads and `#eigenvalue` is the API's; moving the N slider changes the numbers, the URL
//! and the plots to what the API answers for the new N; an invalid value shows its error next
//! to the control and keeps the last good result; each view's screenshot is not blank.
//!
//! Needs `chromium` and `chromedriver` (`apt-get install -y chromium chromium-driver`; or the
//! paths in `CHROMIUM` and `CHROMEDRIVER`). Without them the test says so loudly on stderr and
//! passes, except under CI (`CI` set), where it fails.

mod support;

use fantoccini::{ClientBuilder, Locator};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn tool(env: &str, candidates: &[&str]) -> Option<PathBuf> {
    if let Ok(p) = std::env::var(env) {
        return Some(PathBuf::from(p)).filter(|p| p.exists());
    }
    candidates.iter().map(PathBuf::from).find(|p| p.exists())
}

/// Kills the chromedriver this test started when the test ends, pass or fail.
struct Driver(Child);
impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A screenshot is not blank: many pixels differ from the background and it has many colours.
fn not_blank(png_bytes: &[u8], name: &str) {
    let dec = png::Decoder::new(png_bytes);
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    let bpp = info.line_size / info.width as usize;
    let px: Vec<&[u8]> = buf[..info.buffer_size()].chunks(bpp).collect();
    let bg = px[0];
    let differ = px.iter().filter(|p| **p != bg).count();
    let colours: std::collections::HashSet<&[u8]> = px.iter().copied().collect();
    assert!(
        differ * 20 > px.len() && colours.len() > 50,
        "{name}: the screenshot looks blank ({differ} of {} pixels differ from the first, {} colours)",
        px.len(),
        colours.len()
    );
}

fn save(dir: &Path, name: &str, png: &[u8]) {
    std::fs::write(dir.join(format!("{name}.png")), png).unwrap();
    not_blank(png, name);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_in_chromium() {
    let chromium = tool(
        "CHROMIUM",
        &["/usr/bin/chromium", "/usr/bin/chromium-browser"],
    );
    let driver = tool("CHROMEDRIVER", &["/usr/bin/chromedriver"]);
    let (Some(chromium), Some(driver)) = (chromium, driver) else {
        let msg = "Chromium or ChromeDriver is missing: the browser tests of `peristalsis serve` DID NOT RUN. Install them with `apt-get install -y chromium chromium-driver` (or set CHROMIUM and CHROMEDRIVER).";
        if std::env::var_os("CI").is_some() {
            panic!("{msg}");
        }
        eprintln!("\n{}\n!!! {msg}\n{}\n", "!".repeat(100), "!".repeat(100));
        return;
    };
    let addr = tokio::task::spawn_blocking(|| support::start(Default::default()))
        .await
        .unwrap();
    let port = free_port();
    let _driver = Driver(
        Command::new(&driver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts"),
    );
    let t0 = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "chromedriver did not listen"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let profile = tempfile::tempdir().unwrap();
    let shots = Path::new(env!("CARGO_TARGET_TMPDIR")).join("serve-screenshots");
    std::fs::create_dir_all(&shots).unwrap();
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        json!({
            "binary": chromium,
            "args": ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                     "--no-first-run", "--disable-background-networking",
                     "--disable-component-update", "--disable-sync",
                     "--window-size=1280,900",
                     format!("--user-data-dir={}", profile.path().display())],
        }),
    );
    let c = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
        .capabilities(caps)
        .connect(&format!("http://127.0.0.1:{port}"))
        .await
        .expect("a WebDriver session");
    let base = format!("http://{addr}");
    let api = |s: Value| async move {
        tokio::task::spawn_blocking(move || support::run(addr, &s).json())
            .await
            .unwrap()
    };
    // waits until the page has rendered its `n`-th result (or shows an error)
    let rendered = |n: u64, state: &'static str| {
        let c = c.clone();
        async move {
            let t0 = Instant::now();
            loop {
                let v = c
                    .execute(
                        "return [document.body.dataset.state || '', Number(document.body.dataset.rendered || 0)]",
                        vec![],
                    )
                    .await
                    .unwrap();
                if v[0] == state && v[1].as_u64().unwrap() >= n {
                    return;
                }
                assert!(
                    t0.elapsed() < Duration::from_secs(30),
                    "the page did not reach state {state} with {n} results: {v}"
                );
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        }
    };
    let text = |id: &'static str| {
        let c = c.clone();
        async move { c.find(Locator::Id(id)).await.unwrap().text().await.unwrap() }
    };
    let canvas = |id: &'static str| {
        let c = c.clone();
        async move {
            c.execute(
                &format!("return document.getElementById('{id}').toDataURL()"),
                vec![],
            )
            .await
            .unwrap()
            .as_str()
            .unwrap()
            .to_owned()
        }
    };

    // 1. a URL state: #eigenvalue is the API's eigenvalue for that scenario
    c.goto(&format!(
        "{base}/?command=gait&segments=15&length=1&p=100&w=1"
    ))
    .await
    .unwrap();
    rendered(1, "ok").await;
    let want = api(json!({"command": "gait", "segments": 15, "length": 1, "p": 100, "w": 1})).await;
    let eig: f64 = text("eigenvalue").await.parse().unwrap();
    assert_eq!(eig, want["eigenvalue"].as_f64().unwrap());
    let shown: f64 = text("predicted").await.parse().unwrap();
    assert_eq!(shown, want["displacement_per_period"].as_f64().unwrap());
    let shown: f64 = text("nonlinear").await.parse().unwrap();
    assert_eq!(
        shown,
        want["nonlinear_displacement_per_period"].as_f64().unwrap()
    );
    assert_eq!(text("direction").await, want["direction"].as_str().unwrap());
    tokio::time::sleep(Duration::from_millis(500)).await; // a few frames of the crawler
    save(&shots, "1-gait-n15", &c.screenshot().await.unwrap());
    let before = [
        canvas("plot-moduli").await,
        canvas("plot-phases").await,
        canvas("plot-field").await,
    ];

    // 2. move the N slider to 30: numbers, URL and plots follow, and are the API's
    c.execute(
        "const r = document.getElementById('slider-segments'); r.value = '30'; r.dispatchEvent(new Event('input'));",
        vec![],
    )
    .await
    .unwrap();
    rendered(2, "ok").await;
    let want = api(json!({"command": "gait", "segments": 30, "length": 1, "p": 100, "w": 1})).await;
    let eig30: f64 = text("eigenvalue").await.parse().unwrap();
    assert_eq!(eig30, want["eigenvalue"].as_f64().unwrap());
    assert_ne!(eig30, eig);
    let url = c.current_url().await.unwrap();
    assert!(url.query().unwrap().contains("segments=30"), "{url}");
    let moduli = c
        .execute(
            "return [document.getElementById('ctl-segments').value]",
            vec![],
        )
        .await
        .unwrap();
    assert_eq!(moduli[0], "30");
    // the plotted data are the API's moduli and phases for N = 30
    let plotted = c
        .execute("return [last.result.moduli, last.result.phases]", vec![])
        .await
        .unwrap();
    let floats = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    assert_eq!(floats(&plotted[0]), floats(&want["moduli"]));
    assert_eq!(floats(&plotted[1]), floats(&want["phases"]));
    let after = [
        canvas("plot-moduli").await,
        canvas("plot-phases").await,
        canvas("plot-field").await,
    ];
    for (i, (b, a)) in before.iter().zip(&after).enumerate() {
        assert_ne!(b, a, "plot {i} did not change with N");
    }
    save(&shots, "2-gait-n30", &c.screenshot().await.unwrap());
    // the TOML the download button writes is a scenario `peristalsis run` computes to the same
    let toml = c.execute("return toml(scenario())", vec![]).await.unwrap();
    let src = peristalsis::scenario::Source::inline(toml.as_str().unwrap());
    let lib = peristalsis::scenario::Scenario::parse(&src)
        .and_then(|s| s.compute(Some(&src), false))
        .unwrap_or_else(|e| panic!("{e:#}: {toml}"));
    assert_eq!(lib.summary["eigenvalue"].as_f64(), Some(eig30), "{toml}");

    // 3. an invalid value: the error next to the control, the last good result kept
    let n = c.find(Locator::Id("ctl-segments")).await.unwrap();
    n.clear().await.unwrap();
    n.send_keys("abc").await.unwrap();
    rendered(2, "error").await;
    let err = text("err-segments").await;
    assert!(err.contains("invalid type"), "{err}");
    let class = c
        .find(Locator::Id("f-segments"))
        .await
        .unwrap()
        .attr("class")
        .await
        .unwrap()
        .unwrap();
    assert!(class.contains("invalid"), "{class}");
    let kept: f64 = text("eigenvalue").await.parse().unwrap();
    assert_eq!(kept, eig30);
    save(&shots, "3-gait-invalid", &c.screenshot().await.unwrap());

    // 4. another command from the URL: simulate, its numbers and the crawler
    c.goto(&format!(
        "{base}/?command=simulate&segments=12&length=1&p=100&amplitude=0.3&phase-step=0.5&period=1&periods=4"
    ))
    .await
    .unwrap();
    rendered(1, "ok").await;
    let mut s = json!({"command": "simulate", "segments": 12, "length": 1, "p": 100, "amplitude": 0.3,
        "phase-step": 0.5, "period": 1, "periods": 4, "samples-per-period": 100, "force": 0, "mu": 1});
    let want = api(s.take()).await;
    let shown: f64 = text("nonlinear").await.parse().unwrap();
    assert_eq!(shown, want["displacement_per_period"].as_f64().unwrap());
    tokio::time::sleep(Duration::from_millis(800)).await;
    let crawler = c
        .execute(
            "const c = document.getElementById('crawler'); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; let n = 0; for (let i = 0; i < d.length; i += 4) if (d[i] !== 255 || d[i+1] !== 255 || d[i+2] !== 255) n++; return n;",
            vec![],
        )
        .await
        .unwrap();
    assert!(
        crawler.as_u64().unwrap() > 500,
        "the crawler is not drawn: {crawler}"
    );
    save(&shots, "4-simulate", &c.screenshot().await.unwrap());
    // the other commands' views load with their defaults
    for command in ["wave", "fang", "optimize"] {
        c.goto(&format!("{base}/?command={command}")).await.unwrap();
        rendered(1, "ok").await;
        let url = c.current_url().await.unwrap();
        assert!(
            url.query().unwrap().contains(&format!("command={command}")),
            "{url}"
        );
        save(
            &shots,
            &format!("5-{command}"),
            &c.screenshot().await.unwrap(),
        );
    }
    c.close().await.unwrap();
    eprintln!("browser screenshots: {}", shots.display());
}
