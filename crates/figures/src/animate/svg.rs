//! The animated SVG (SMIL) of a [`Scene`]: the static items as text, each segment one
//! `<rect>` with one discrete `<animate>` per attribute that changes (values without
//! keyTimes: each holds for an equal share of the duration), and the clock as one group per
//! frame, visible during its frame. Text is placed and sized as the bitmap's (plotters with
//! the bundled DejaVu Sans), so both formats show the same picture.

use super::Frames;
use super::scene::{
    Anchor, BLACK_K, HEIGHT, Item, OUTLINE, Rgb, Scene, Seg, WHITE_K, WIDTH, diverging, grey, hex,
    level_colour,
};
use crate::plot::short;
use std::fmt::Write as _;

fn f2(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() {
        "0".into()
    } else {
        s.to_string()
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Ascender minus descender of DejaVu Sans, in em (the bitmap's font scale).
const FONT_HEIGHT_EM: f64 = (1901.0 + 483.0) / 2048.0;

fn svg_text(
    out: &mut String,
    at: (f64, f64),
    size: f64,
    colour: Rgb,
    anchor: Anchor,
    text: &str,
    extra: &str,
) {
    let anchor = match anchor {
        Anchor::Left => "start",
        Anchor::Middle => "middle",
        Anchor::Right => "end",
    };
    // the bitmap's text (plotters + ab_glyph) scales the font to `size` pixels from descender
    // to ascender and puts the baseline `size / 2` below the anchor: the same here
    let _ = write!(
        out,
        "<text x=\"{}\" y=\"{}\" font-size=\"{}\" fill=\"{}\" text-anchor=\"{anchor}\"{extra}>{}",
        f2(at.0),
        f2(at.1 + 0.5 * size),
        f2(size / FONT_HEIGHT_EM),
        hex(colour),
        escape(text)
    );
}

pub(super) fn svg(scene: &Scene, frames: &Frames, frame_seconds: f64) -> String {
    let count = frames.times.len();
    let dur = format!("{}s", short(&format!("{}", frame_seconds * count as f64)));
    let mut o = String::new();
    let _ = writeln!(
        o,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{HEIGHT}\" viewBox=\"0 0 {WIDTH} {HEIGHT}\" font-family=\"sans-serif\" data-frames=\"{count}\" data-period=\"{}\" data-duration=\"{dur}\" data-x-origin=\"{:?}\" data-x-scale=\"{:?}\">",
        frames.period, scene.x_origin, scene.x_scale
    );
    let _ = writeln!(
        o,
        "<rect width=\"{WIDTH}\" height=\"{HEIGHT}\" fill=\"{}\"/>",
        hex(grey(WHITE_K))
    );
    for item in &scene.items {
        match item {
            Item::Line {
                from,
                to,
                colour,
                dashed,
            } => {
                let _ = writeln!(
                    o,
                    "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"1\"{}/>",
                    f2(from.0),
                    f2(from.1),
                    f2(to.0),
                    f2(to.1),
                    hex(*colour),
                    if *dashed {
                        " stroke-dasharray=\"4 3\""
                    } else {
                        ""
                    }
                );
            }
            Item::Text {
                at,
                size,
                colour,
                anchor,
                text,
            } => {
                svg_text(&mut o, *at, *size, *colour, *anchor, text, "");
                o.push_str("</text>\n");
            }
            Item::Bar { at, w, h } => {
                let _ = writeln!(o, "<defs><linearGradient id=\"strain-map\">");
                for s in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                    let _ = writeln!(
                        o,
                        "<stop offset=\"{}\" stop-color=\"{}\"/>",
                        f2(0.5 * (s + 1.0)),
                        hex(diverging(s))
                    );
                }
                let _ = writeln!(o, "</linearGradient></defs>");
                let _ = writeln!(
                    o,
                    "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"url(#strain-map)\" stroke=\"{}\" stroke-width=\"0.5\"/>",
                    f2(at.0),
                    f2(at.1),
                    f2(*w),
                    f2(*h),
                    hex(grey(OUTLINE))
                );
            }
        }
    }
    // the segments: one rectangle each, its attributes animated frame by frame (discrete
    // values without keyTimes: each value holds for an equal share of the duration)
    let segs: Vec<Vec<Seg>> = (0..count).map(|i| scene.segments(frames, i)).collect();
    let n = segs[0].len();
    let anim = |o: &mut String, attr: &str, values: &[String]| {
        if values.iter().all(|v| *v == values[0]) {
            return;
        }
        let _ = writeln!(
            o,
            "<animate attributeName=\"{attr}\" dur=\"{dur}\" repeatCount=\"indefinite\" calcMode=\"discrete\" values=\"{}\"/>",
            values.join(";")
        );
    };
    let _ = writeln!(
        o,
        "<g id=\"body\" stroke=\"{}\" stroke-width=\"1\">",
        hex(grey(OUTLINE))
    );
    for j in 0..n {
        let col =
            |f: &dyn Fn(&Seg) -> String| -> Vec<String> { segs.iter().map(|s| f(&s[j])).collect() };
        let x = col(&|s| f2(s.x));
        let w = col(&|s| f2(s.w));
        let y = col(&|s| f2(s.y));
        let h = col(&|s| f2(s.h));
        let fill = col(&|s| hex(level_colour(s.level)));
        let _ = writeln!(
            o,
            "<rect class=\"segment\" data-segment=\"{}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\">",
            j + 1,
            x[0],
            y[0],
            w[0],
            h[0],
            fill[0]
        );
        anim(&mut o, "x", &x);
        anim(&mut o, "width", &w);
        anim(&mut o, "y", &y);
        anim(&mut o, "height", &h);
        anim(&mut o, "fill", &fill);
        o.push_str("</rect>\n");
    }
    o.push_str("</g>\n");
    // the clock: one text per frame, visible during its frame
    let _ = writeln!(o, "<g id=\"clock\">");
    for i in 0..count {
        let visible = if i == 0 { "visible" } else { "hidden" };
        let c = count as f64;
        let (values, times) = if i == 0 {
            ("visible;hidden".to_string(), format!("0;{}", 1.0 / c))
        } else if i + 1 == count {
            ("hidden;visible".to_string(), format!("0;{}", i as f64 / c))
        } else {
            (
                "hidden;visible;hidden".to_string(),
                format!("0;{};{}", i as f64 / c, (i + 1) as f64 / c),
            )
        };
        let _ = writeln!(
            o,
            "<g visibility=\"{visible}\"><animate attributeName=\"visibility\" dur=\"{dur}\" repeatCount=\"indefinite\" calcMode=\"discrete\" values=\"{values}\" keyTimes=\"{times}\"/>"
        );
        for (at, text) in scene.clock_text(frames, i) {
            svg_text(
                &mut o,
                at,
                scene.clock_size,
                grey(BLACK_K),
                Anchor::Left,
                &text,
                "",
            );
            o.push_str("</text>");
        }
        o.push_str("</g>\n");
    }
    o.push_str("</g>\n</svg>\n");
    o
}
