//! End-to-end tests of `peristalsis animate`: the SVG and GIF files of the Figure 7 gait, the
//! animated motion against `peristalsis simulate`, and bad input (clear message, non-zero
//! exit, no file written).

mod common;
use common::{fails_with, ok, root};

use std::path::Path;

fn fig7() -> String {
    root()
        .join("configs/fig7_gait_n25.toml")
        .to_string_lossy()
        .into_owned()
}

/// The files in `dir` (temporary files included).
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// `(attribute → values)` of the `<animate>` children of an element.
fn animations(node: roxmltree::Node) -> Vec<(String, Vec<String>)> {
    node.children()
        .filter(|c| c.has_tag_name("animate"))
        .map(|c| {
            assert_eq!(c.attribute("repeatCount"), Some("indefinite"));
            (
                c.attribute("attributeName").unwrap().to_string(),
                c.attribute("values")
                    .unwrap()
                    .split(';')
                    .map(str::to_string)
                    .collect(),
            )
        })
        .collect()
}

fn values(node: roxmltree::Node, attr: &str) -> Vec<String> {
    animations(node)
        .into_iter()
        .find(|(a, _)| a == attr)
        .map(|(_, v)| v)
        .unwrap_or_else(|| panic!("no animation of `{attr}`"))
}

fn rgb(hex: &str) -> [f64; 3] {
    let h = hex.trim_start_matches('#');
    let c = |i: usize| u8::from_str_radix(&h[i..i + 2], 16).unwrap() as f64;
    [c(0), c(2), c(4)]
}

#[test]
fn fig7_svg_holds_25_animated_segments() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig7.svg");
    ok(&["animate", &fig7(), "--out", out.to_str().unwrap()]);
    assert_eq!(
        listing(dir.path()),
        ["fig7.svg"],
        "temporary file left behind"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.len() < 2_000_000, "SVG of {} bytes", text.len());
    let doc = roxmltree::Document::parse(&text).expect("the SVG is XML");
    let svg = doc.root_element();
    assert!(svg.has_tag_name("svg"));
    assert_eq!(svg.attribute("data-frames"), Some("96"));
    let segs: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("rect") && n.attribute("class") == Some("segment"))
        .collect();
    assert_eq!(segs.len(), 25);
    let (mut blue, mut red) = (false, false);
    for s in &segs {
        for attr in ["x", "width", "y", "height", "fill"] {
            assert_eq!(
                values(*s, attr).len(),
                96,
                "segment {:?} {attr}",
                s.attribute("data-segment")
            );
        }
        for f in values(*s, "fill") {
            let c = rgb(&f);
            blue |= c[2] > c[0] + 60.0;
            red |= c[0] > c[2] + 60.0;
        }
    }
    assert!(blue && red, "the strains should show both signs");
    // title, caption with the scaling, legend, clock
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").to_string())
        .collect();
    let all = texts.join("\n");
    for needle in [
        "N = 25",
        "p = 100",
        "scaled ×",
        "max |ε| = 0.25",
        "+0.25",
        "t/T = 1.50",
    ] {
        assert!(all.contains(needle), "no text `{needle}` in\n{all}");
    }
}

#[test]
fn fig7_gif_decodes_with_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig7.gif");
    ok(&[
        "animate",
        &fig7(),
        "--out",
        out.to_str().unwrap(),
        "--periods",
        "1",
        "--frames-per-period",
        "20",
        "--seconds-per-period",
        "1.5",
    ]);
    assert_eq!(listing(dir.path()), ["fig7.gif"]);
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut d = opts
        .read_info(std::fs::File::open(&out).unwrap())
        .expect("a GIF");
    let (w, h) = (d.width(), d.height());
    assert_eq!((w, h), (720, 270));
    assert_eq!(d.repeat(), gif::Repeat::Infinite);
    let palette = d.global_palette().expect("a global palette").to_vec();
    let mut count = 0;
    let mut delay = 0u32;
    let mut first_colours = std::collections::BTreeSet::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height, f.left, f.top), (w, h, 0, 0));
        assert!(f.palette.is_none(), "frames use the global palette");
        if count == 0 {
            let t = f.transparent;
            assert!(
                f.buffer.iter().all(|&i| Some(i) != t),
                "first frame complete"
            );
            first_colours.extend(f.buffer.iter().copied());
        }
        delay += f.delay as u32;
        count += 1;
    }
    assert_eq!(count, 20);
    assert_eq!(delay, 150, "20 frames over 1.5 s");
    // the first frame shows text (greys), white and both ends of the strain map
    let c = |i: u8| {
        let i = i as usize * 3;
        [
            palette[i] as f64,
            palette[i + 1] as f64,
            palette[i + 2] as f64,
        ]
    };
    assert!(first_colours.iter().any(|&i| c(i) == [0.0, 0.0, 0.0]));
    assert!(first_colours.iter().any(|&i| c(i) == [255.0, 255.0, 255.0]));
    assert!(first_colours.iter().any(|&i| c(i)[2] > c(i)[0] + 60.0));
    assert!(first_colours.iter().any(|&i| c(i)[0] > c(i)[2] + 60.0));
}

/// `t, x0, xN` of `peristalsis simulate --format csv`.
fn trajectory(args: &[&str]) -> Vec<[f64; 3]> {
    let out = ok(args);
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// The animated tail and head positions, in world units, and the strain colours and heights.
struct Animated {
    tail: Vec<f64>,
    head: Vec<f64>,
    fills: Vec<Vec<[f64; 3]>>,
    heights: Vec<Vec<f64>>,
    /// world units per pixel
    resolution: f64,
}

fn animated(svg: &Path) -> Animated {
    let text = std::fs::read_to_string(svg).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let root = doc.root_element();
    let origin: f64 = root.attribute("data-x-origin").unwrap().parse().unwrap();
    let scale: f64 = root.attribute("data-x-scale").unwrap().parse().unwrap();
    let segs: Vec<_> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("segment"))
        .collect();
    let nums = |n: roxmltree::Node, a: &str| -> Vec<f64> {
        values(n, a).iter().map(|v| v.parse().unwrap()).collect()
    };
    let world = |p: f64| (p - origin) / scale;
    let tail = nums(segs[0], "x").into_iter().map(world).collect();
    let last = *segs.last().unwrap();
    let head = nums(last, "x")
        .iter()
        .zip(nums(last, "width"))
        .map(|(x, w)| world(x + w))
        .collect();
    Animated {
        tail,
        head,
        fills: segs
            .iter()
            .map(|s| values(*s, "fill").iter().map(|f| rgb(f)).collect())
            .collect(),
        heights: segs.iter().map(|s| nums(*s, "height")).collect(),
        resolution: 1.0 / scale,
    }
}

#[test]
fn the_animation_moves_as_the_dynamics() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("worm.toml");
    // Δφ = π/4, written as its shortest round-trip decimal
    let dphi = format!("{}", std::f64::consts::FRAC_PI_4);
    std::fs::write(
        &scenario,
        format!("command = \"simulate\"\nsegments = 8\nlength = 1.0\np = 100\namplitude = 0.3\nphase-step = {dphi}\nperiod = 1.0\nperiods = 7\n"),
    )
    .unwrap();
    let sc = scenario.to_str().unwrap();
    let sim = |amp: &str| {
        trajectory(&[
            "simulate",
            "--segments",
            "8",
            "--length",
            "1",
            "--p",
            "100",
            "--amplitude",
            amp,
            "--phase-step",
            &dphi,
            "--period",
            "1",
            "--periods",
            "2",
            "--samples-per-period",
            "12",
            "--format",
            "csv",
        ])
    };
    for (max_strain, amp) in [(None, 0.3), (Some("0.15"), 0.15)] {
        let out = dir.path().join("worm.svg");
        let mut args = vec![
            "animate",
            sc,
            "--out",
            out.to_str().unwrap(),
            "--periods",
            "2",
            "--frames-per-period",
            "12",
        ];
        if let Some(s) = max_strain {
            args.extend(["--max-strain", s]);
        }
        ok(&args);
        let a = animated(&out);
        let traj = sim(&amp.to_string());
        assert_eq!(a.tail.len(), 24);
        assert_eq!(traj.len(), 25);
        // pixel values carry two decimals: x to 0.005 px, x + width to 0.01 px
        let tol = 0.011 * a.resolution;
        for i in 0..24 {
            assert!(
                (a.tail[i] - traj[i][1]).abs() <= tol,
                "frame {i}: tail {} vs x0 {} (tol {tol})",
                a.tail[i],
                traj[i][1]
            );
            assert!(
                (a.head[i] - traj[i][2]).abs() <= tol,
                "frame {i}: head {} vs xN {}",
                a.head[i],
                traj[i][2]
            );
        }
        // the body really moves (IPD peristalsis with 0 < Δφ < π and p > 1: to the right)
        assert!(traj[23][1] - traj[0][1] > 100.0 * tol, "{traj:?}");
        // colours and heights follow ε_n(t) = A sin(2πt + nΔφ): blue where contracted, red
        // where extended, height · √(1 + ε) constant
        let mut h0 = Vec::new();
        for n in 0..8 {
            for i in 0..24 {
                let t = i as f64 / 12.0;
                let e = amp
                    * (std::f64::consts::TAU * t + (n + 1) as f64 * std::f64::consts::FRAC_PI_4)
                        .sin();
                let c = a.fills[n][i];
                if e < -0.2 * amp {
                    assert!(
                        c[2] > c[0],
                        "segment {} frame {i}: ε = {e}, fill {c:?}",
                        n + 1
                    );
                } else if e > 0.2 * amp {
                    assert!(
                        c[0] > c[2],
                        "segment {} frame {i}: ε = {e}, fill {c:?}",
                        n + 1
                    );
                }
                h0.push(a.heights[n][i] * (1.0 + e).sqrt());
            }
        }
        let (lo, hi) = h0
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
        assert!(hi - lo < 0.02, "height · √(1 + ε) from {lo} to {hi}");
    }
}

#[test]
fn bad_input_is_a_clear_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let svg = d.join("a.svg");
    let o = svg.to_str().unwrap();
    let f7 = fig7();
    fails_with(
        &["animate", &f7, "--out", d.join("a.png").to_str().unwrap()],
        &["--out", "a.png", ".svg", ".gif"],
    );
    fails_with(
        &["animate", &f7, "--out", d.join("a").to_str().unwrap()],
        &["--out", "no extension"],
    );
    fails_with(
        &["animate", &f7, "--out", o, "--periods", "0"],
        &["--periods", "K ≥ 1"],
    );
    fails_with(
        &["animate", &f7, "--out", o, "--frames-per-period", "1"],
        &["--frames-per-period", "≥ 2"],
    );
    for s in ["0", "-1", "inf"] {
        fails_with(
            &["animate", &f7, "--out", o, "--seconds-per-period", s],
            &["--seconds-per-period", "> 0"],
        );
    }
    for s in ["1", "1.5", "0", "-0.2"] {
        fails_with(
            &["animate", &f7, "--out", o, "--max-strain", s],
            &["--max-strain", &format!("max-strain = {s}"), "0 < S < 1"],
        );
    }
    fails_with(
        &[
            "animate",
            d.join("missing.toml").to_str().unwrap(),
            "--out",
            o,
        ],
        &["cannot read scenario", "missing.toml"],
    );
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_string_lossy().into_owned()
    };
    let typo = write(
        "typo.toml",
        "command = \"gait\"\nsegments = 5\nlenght = 1.0\np = 100\nw = 1\n",
    );
    fails_with(
        &["animate", &typo, "--out", o],
        &["typo.toml:3:1", "lenght"],
    );
    let wave = write(
        "wave.toml",
        "command = \"wave\"\nshape = \"smooth\"\namplitude = 0.6\nspeed = 1.5\nlength = 1\np = 2\nt-end = 4\n",
    );
    fails_with(
        &["animate", &wave, "--out", o],
        &["wave.toml:1", "gait, fang or simulate", "continuous"],
    );
    let crawl = write("crawl.toml", "command = \"crawl\"\n");
    fails_with(
        &["animate", &crawl, "--out", o],
        &["unknown command `crawl`"],
    );
    let sim = |extra: &str| {
        format!(
            "command = \"simulate\"\nsegments = 4\nlength = 1.0\np = 10\nphase-step = 0.5\nperiod = 1.0\nperiods = 1\n{extra}"
        )
    };
    let folded = write("folded.toml", &sim("amplitude = 1.2\n"));
    fails_with(
        &["animate", &folded, "--out", o],
        &["folded.toml:8", "amplitude", "1 + ε > 0"],
    );
    let pushed = write("pushed.toml", &sim("amplitude = 0.2\nforce = -0.1\n"));
    fails_with(
        &["animate", &pushed, "--out", o],
        &["pushed.toml:9", "force"],
    );
    // an output directory that cannot exist (its parent is a file)
    let file = write("plain", "");
    fails_with(
        &["animate", &sim_ok(d), "--out", &format!("{file}/a.svg")],
        &["output directory", "plain"],
    );
    assert!(!svg.exists());
    let left: Vec<String> = listing(d)
        .into_iter()
        .filter(|n| !n.ends_with(".toml") && n != "plain")
        .collect();
    assert!(left.is_empty(), "files left behind: {left:?}");
}

/// A small valid simulate scenario in `dir`.
fn sim_ok(dir: &Path) -> String {
    let p = dir.join("small.toml");
    std::fs::write(
        &p,
        "command = \"simulate\"\nsegments = 3\nlength = 1.0\np = 10\namplitude = 0.2\nphase-step = 0.5\nperiod = 1.0\nperiods = 1\n",
    )
    .unwrap();
    p.to_string_lossy().into_owned()
}
