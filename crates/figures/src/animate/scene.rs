//! The scene both renderers draw, in pixels of a 720 × 270 picture: the static items (title,
//! wrapped caption, ground with ticks fixed in the world frame, the dashed start marker of the
//! front end, the strain colour bar: [`Item`]) and, per frame, the segments ([`Seg`]: a
//! rectangle from `x_{n−1}` to `x_n` of height `∝ 1/√(1+ε)`, coloured by one of `2·HALF + 1`
//! strain levels of the diverging map, symmetric about 0 over the whole animation) and the
//! clock (`t/T` and the displacement of `x0`). One description, so the SVG and the GIF show
//! the same picture and the same colours.

use super::Frames;
use plotters::prelude::*;

pub(super) const WIDTH: u32 = 720;
pub(super) const HEIGHT: u32 = 270;
const PAD: f64 = 16.0;
/// Strain levels of the colour map on each side of 0 (2·HALF + 1 colours).
pub(super) const HALF: i32 = 110;
/// Greys of the GIF palette (text antialiasing, lines).
pub(super) const GREYS: usize = 32;

pub(super) type Rgb = [u8; 3];

pub(super) fn grey(k: usize) -> Rgb {
    let v = (k as f64 * 255.0 / (GREYS - 1) as f64).round() as u8;
    [v, v, v]
}
pub(super) const BLACK_K: usize = 0;
const TEXT_DIM: usize = 11;
pub(super) const OUTLINE: usize = 7;
const GROUND: usize = 5;
const MARKER: usize = 13;
pub(super) const WHITE_K: usize = GREYS - 1;

/// The project's diverging map on `s ∈ [−1, 1]` (blue contracted, white 0, red extended).
pub(super) fn diverging(s: f64) -> Rgb {
    let c = crate::plot::diverging(s);
    [c.0, c.1, c.2]
}

pub(super) fn level_colour(level: i32) -> Rgb {
    diverging(level as f64 / HALF as f64)
}

pub(super) fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Anchor {
    Left,
    Middle,
    Right,
}

/// A static drawing item, in pixels.
pub(super) enum Item {
    Line {
        from: (f64, f64),
        to: (f64, f64),
        colour: Rgb,
        dashed: bool,
    },
    Text {
        at: (f64, f64),
        size: f64,
        colour: Rgb,
        anchor: Anchor,
        text: String,
    },
    /// The colour bar of the legend, `−1..1` from left to right.
    Bar { at: (f64, f64), w: f64, h: f64 },
}

/// One segment in one frame, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Seg {
    pub(super) x: f64,
    pub(super) w: f64,
    pub(super) y: f64,
    pub(super) h: f64,
    pub(super) level: i32,
}

pub(super) struct Scene {
    pub(super) items: Vec<Item>,
    /// `px = x_origin + x_scale · x`.
    pub(super) x_origin: f64,
    pub(super) x_scale: f64,
    pub(super) ground: f64,
    h0: f64,
    range: f64,
    /// The per-frame text (time and displacement): position, size.
    clock: (f64, f64),
    pub(super) clock_size: f64,
}

/// A round step (1, 2 or 5 × 10^k) not below `raw`.
fn round_step(raw: f64) -> f64 {
    let e = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * e)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * e)
}

fn text_width(text: &str, size: f64) -> f64 {
    ("sans-serif", size)
        .into_font()
        .box_size(text)
        .map(|(w, _)| w as f64)
        .unwrap_or(0.6 * size * text.chars().count() as f64)
}

/// Greedy word wrap to `width` pixels.
fn wrap(text: &str, size: f64, width: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if !line.is_empty() && text_width(&candidate, size) > width {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

fn signed(x: f64, decimals: usize) -> String {
    let s = format!("{:.decimals$}", x.abs());
    if s.trim_start_matches(['0', '.']).is_empty() {
        s
    } else if x < 0.0 {
        format!("−{s}")
    } else {
        format!("+{s}")
    }
}

impl Scene {
    pub(super) fn new(frames: &Frames, title: &str, caption: &str) -> Scene {
        let (w, h) = (WIDTH as f64, HEIGHT as f64);
        let n = frames.strains[0].len();
        let mut items = Vec::new();
        // title (shrunk to fit) and caption (wrapped)
        let mut title_size = 17.0;
        while title_size > 11.0 && text_width(title, title_size) > w - 2.0 * PAD + 8.0 {
            title_size -= 1.0;
        }
        items.push(Item::Text {
            at: (PAD - 4.0, 8.0),
            size: title_size,
            colour: grey(BLACK_K),
            anchor: Anchor::Left,
            text: title.to_string(),
        });
        let cap_size = 12.0;
        let mut y = 32.0;
        for line in wrap(caption, cap_size, w - 2.0 * PAD + 8.0)
            .into_iter()
            .take(4)
        {
            items.push(Item::Text {
                at: (PAD - 4.0, y),
                size: cap_size,
                colour: grey(TEXT_DIM),
                anchor: Anchor::Left,
                text: line,
            });
            y += 15.0;
        }
        let label_top = y + 6.0;
        let body_top = label_top + 18.0;
        let ground = h - 62.0;
        // colour range and heights over the whole animation
        let (mut lo_e, mut hi_abs) = (0.0f64, 0.0f64);
        for e in frames.strains.iter().flatten() {
            lo_e = lo_e.min(*e);
            hi_abs = hi_abs.max(e.abs());
        }
        let range = if hi_abs > 0.0 { hi_abs } else { 1.0 };
        let tallest = 1.0 / (1.0 + lo_e).sqrt();
        let h0 = (40.0f64).min((ground - body_top) / tallest).max(4.0);
        // the view: the body over all frames, with a margin
        let (mut x_lo, mut x_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for x in &frames.nodes {
            x_lo = x_lo.min(x[0]);
            x_hi = x_hi.max(x[n]);
        }
        let span = (x_hi - x_lo).max(1e-300);
        let (v_lo, v_hi) = (x_lo - 0.04 * span, x_hi + 0.04 * span);
        let x_scale = (w - 2.0 * PAD) / (v_hi - v_lo);
        let x_origin = PAD - x_scale * v_lo;
        let px = |x: f64| x_origin + x_scale * x;
        // ground and ticks fixed in the world frame
        items.push(Item::Line {
            from: (PAD, ground),
            to: (w - PAD, ground),
            colour: grey(GROUND),
            dashed: false,
        });
        let step = round_step((v_hi - v_lo) / 12.0);
        let decimals = (-step.log10()).ceil().max(0.0) as usize;
        let label_every = [1usize, 2, 5, 10]
            .into_iter()
            .find(|&k| k as f64 * step * x_scale >= 44.0)
            .unwrap_or(10);
        let first = (v_lo / step).ceil() as i64;
        let last = (v_hi / step).floor() as i64;
        for k in first..=last {
            let x = px(k as f64 * step);
            let major = k.rem_euclid(label_every as i64) == 0;
            items.push(Item::Line {
                from: (x, ground),
                to: (x, ground + if major { 7.0 } else { 4.0 }),
                colour: grey(GROUND),
                dashed: false,
            });
            if major {
                let v = k as f64 * step;
                let text = format!("{:.decimals$}", v);
                let text = if text.trim_start_matches(['-', '0', '.']).is_empty() {
                    text.trim_start_matches('-').to_string()
                } else {
                    text.replace('-', "−")
                };
                items.push(Item::Text {
                    at: (x, ground + 10.0),
                    size: 10.0,
                    colour: grey(TEXT_DIM),
                    anchor: Anchor::Middle,
                    text,
                });
            }
        }
        items.push(Item::Text {
            at: (w - PAD + 3.0, ground - 6.0),
            size: 10.0,
            colour: grey(TEXT_DIM),
            anchor: Anchor::Left,
            text: "x".into(),
        });
        // the front end at t = 0: x_N if the body moves right, x_0 if it moves left
        let moved = frames.nodes[frames.nodes.len() - 1][0] - frames.nodes[0][0];
        let (start, which) = if moved >= 0.0 {
            (frames.nodes[0][n], "front (x_N)")
        } else {
            (frames.nodes[0][0], "front (x_0)")
        };
        let mx = px(start);
        items.push(Item::Line {
            from: (mx, label_top + 14.0),
            to: (mx, ground),
            colour: grey(MARKER),
            dashed: true,
        });
        let label = format!("{which} at t = 0");
        let lw = text_width(&label, 11.0);
        let (lx, anchor) = if mx + lw / 2.0 > w - PAD {
            (mx + 3.0, Anchor::Right)
        } else if mx - lw / 2.0 < PAD {
            (mx - 3.0, Anchor::Left)
        } else {
            (mx, Anchor::Middle)
        };
        items.push(Item::Text {
            at: (lx, label_top),
            size: 11.0,
            colour: grey(MARKER),
            anchor,
            text: label,
        });
        // legend
        let (bar_w, bar_h) = (150.0, 10.0);
        let bar_x = w - PAD - bar_w - 8.0;
        let bar_y = h - 34.0;
        items.push(Item::Bar {
            at: (bar_x, bar_y),
            w: bar_w,
            h: bar_h,
        });
        items.push(Item::Text {
            at: (bar_x - 8.0, bar_y - 1.0),
            size: 11.0,
            colour: grey(BLACK_K),
            anchor: Anchor::Right,
            text: "strain ε".into(),
        });
        let digits = if range >= 0.1 {
            2
        } else {
            (2.0 - range.log10().floor()) as usize
        };
        for (s, at) in [(-range, 0.0), (0.0, 0.5), (range, 1.0)] {
            items.push(Item::Text {
                at: (bar_x + at * bar_w, bar_y + bar_h + 3.0),
                size: 10.0,
                colour: grey(TEXT_DIM),
                anchor: Anchor::Middle,
                text: if s == 0.0 {
                    "0".into()
                } else {
                    signed(s, digits)
                },
            });
        }
        Scene {
            items,
            x_origin,
            x_scale,
            ground,
            h0,
            range,
            clock: (PAD - 4.0, h - 36.0),
            clock_size: 14.0,
        }
    }

    pub(super) fn segments(&self, frames: &Frames, i: usize) -> Vec<Seg> {
        let x = &frames.nodes[i];
        frames.strains[i]
            .iter()
            .enumerate()
            .map(|(j, &e)| {
                let (a, b) = (
                    self.x_origin + self.x_scale * x[j],
                    self.x_origin + self.x_scale * x[j + 1],
                );
                let h = self.h0 / (1.0 + e).max(1e-12).sqrt();
                Seg {
                    x: a,
                    w: b - a,
                    y: self.ground - h,
                    h,
                    level: ((e / self.range) * HALF as f64)
                        .round()
                        .clamp(-HALF as f64, HALF as f64) as i32,
                }
            })
            .collect()
    }

    /// The per-frame texts (time, displacement) and where they start.
    pub(super) fn clock_text(&self, frames: &Frames, i: usize) -> [((f64, f64), String); 2] {
        let moved = frames.nodes[i][0] - frames.nodes[0][0];
        let scale = frames.segment_length * frames.strains[0].len() as f64;
        let decimals = (3.0 - scale.log10().floor()).clamp(0.0, 12.0) as usize;
        [
            (
                self.clock,
                format!("t/T = {:.2}", frames.times[i] / frames.period),
            ),
            (
                (self.clock.0 + 8.0 * self.clock_size, self.clock.1),
                format!("x0 − x0(0) = {}", signed(moved, decimals)),
            ),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_steps() {
        assert_eq!(round_step(1.3), 2.0);
        assert_eq!(round_step(0.3), 0.5);
        assert_eq!(round_step(5.0), 5.0);
        assert!((round_step(0.07) - 0.1).abs() < 1e-15);
    }
}
