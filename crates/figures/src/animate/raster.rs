//! The animated GIF of a [`Scene`]: the static items drawn once with plotters' bitmap backend
//! and the bundled DejaVu Sans, each frame's segments and clock drawn over a copy, encoded with
//! the `gif` crate on one global palette ([`palette`]: greys for text, every strain level of
//! the map one exact entry), each frame after the first storing only the pixels that changed
//! (the others transparent), and delays rounded so that the total duration stays exact
//! ([`delays`]).

use super::Frames;
use super::scene::{
    Anchor, BLACK_K, GREYS, HALF, HEIGHT, Item, OUTLINE, Rgb, Scene, WHITE_K, WIDTH, grey,
    level_colour,
};
use anyhow::{Result, anyhow};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::HashMap;

/// The global palette: 0 transparent (never drawn), greys, then the strain levels.
fn palette() -> Vec<Rgb> {
    let mut p = vec![[255, 0, 255]];
    p.extend((0..GREYS).map(grey));
    p.extend((-HALF..=HALF).map(level_colour));
    p
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn font(size: f64, colour: Rgb, anchor: Anchor) -> TextStyle<'static> {
    let h = match anchor {
        Anchor::Left => HPos::Left,
        Anchor::Middle => HPos::Center,
        Anchor::Right => HPos::Right,
    };
    ("sans-serif", size)
        .into_font()
        .color(&rgb(colour))
        .pos(Pos::new(h, VPos::Top))
}

fn ipx(v: f64) -> i32 {
    v.round() as i32
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn draw_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing the animation: {e:?}")
}

fn draw_static(root: &Area, scene: &Scene) -> Result<()> {
    root.fill(&rgb(grey(WHITE_K))).map_err(draw_err)?;
    for item in &scene.items {
        match item {
            Item::Line {
                from,
                to,
                colour,
                dashed,
            } => {
                let (x0, y0, x1, y1) = (from.0, from.1, to.0, to.1);
                let len = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
                let pieces: Vec<(f64, f64)> = if *dashed {
                    (0..)
                        .map(|k| (7.0 * k as f64, 7.0 * k as f64 + 4.0))
                        .take_while(|p| p.0 < len)
                        .map(|(a, b)| (a / len, (b / len).min(1.0)))
                        .collect()
                } else {
                    vec![(0.0, 1.0)]
                };
                for (a, b) in pieces {
                    let p = |u: f64| (ipx(x0 + u * (x1 - x0)), ipx(y0 + u * (y1 - y0)));
                    root.draw(&PathElement::new(vec![p(a), p(b)], rgb(*colour)))
                        .map_err(draw_err)?;
                }
            }
            Item::Text {
                at,
                size,
                colour,
                anchor,
                text,
            } => {
                root.draw(&Text::new(
                    text.clone(),
                    (ipx(at.0), ipx(at.1)),
                    font(*size, *colour, *anchor),
                ))
                .map_err(draw_err)?;
            }
            Item::Bar { at, w, h } => {
                let (x0, x1) = (ipx(at.0), ipx(at.0 + w));
                let (y0, y1) = (ipx(at.1), ipx(at.1 + h));
                for x in x0..x1 {
                    let s = -1.0 + 2.0 * ((x - x0) as f64 + 0.5) / (x1 - x0) as f64;
                    let level = (s * HALF as f64).round() as i32;
                    root.draw(&Rectangle::new(
                        [(x, y0), (x + 1, y1)],
                        rgb(level_colour(level)).filled(),
                    ))
                    .map_err(draw_err)?;
                }
                root.draw(&Rectangle::new(
                    [(x0, y0), (x1, y1)],
                    rgb(grey(OUTLINE)).stroke_width(1),
                ))
                .map_err(draw_err)?;
            }
        }
    }
    Ok(())
}

fn draw_frame(root: &Area, scene: &Scene, frames: &Frames, i: usize) -> Result<()> {
    for s in scene.segments(frames, i) {
        let corners = [(ipx(s.x), ipx(s.y)), (ipx(s.x + s.w), ipx(scene.ground))];
        root.draw(&Rectangle::new(
            corners,
            rgb(level_colour(s.level)).filled(),
        ))
        .map_err(draw_err)?;
        root.draw(&Rectangle::new(corners, rgb(grey(OUTLINE)).stroke_width(1)))
            .map_err(draw_err)?;
    }
    for (at, text) in scene.clock_text(frames, i) {
        root.draw(&Text::new(
            text,
            (ipx(at.0), ipx(at.1)),
            font(scene.clock_size, grey(BLACK_K), Anchor::Left),
        ))
        .map_err(draw_err)?;
    }
    Ok(())
}

/// Delays in hundredths of a second, rounded so that the total stays exact; at least 2
/// (viewers slow shorter delays down).
fn delays(count: usize, frame_seconds: f64) -> Vec<u16> {
    let cs = |i: usize| (100.0 * frame_seconds * i as f64).round();
    (0..count)
        .map(|i| (cs(i + 1) - cs(i)).clamp(2.0, u16::MAX as f64) as u16)
        .collect()
}

pub(super) fn gif_bytes(scene: &Scene, frames: &Frames, frame_seconds: f64) -> Result<Vec<u8>> {
    let (w, h) = (WIDTH as usize, HEIGHT as usize);
    if frame_seconds < 0.02 {
        eprintln!(
            "warning: GIF frames last at least 0.02 s (requested {frame_seconds:.4} s per frame); the GIF plays slower than --seconds-per-period asks"
        );
    }
    let pal = palette();
    let flat: Vec<u8> = pal.iter().flatten().copied().collect();
    let mut cache: HashMap<Rgb, u8> = HashMap::new();
    for (i, c) in pal.iter().enumerate().skip(1) {
        cache.entry(*c).or_insert(i as u8);
    }
    let mut index_of = |c: Rgb| -> u8 {
        *cache.entry(c).or_insert_with(|| {
            let d = |p: &Rgb| -> i32 {
                (0..3)
                    .map(|k| (p[k] as i32 - c[k] as i32).pow(2))
                    .sum::<i32>()
            };
            (1..pal.len()).min_by_key(|&i| d(&pal[i])).unwrap_or(1) as u8
        })
    };
    let mut base = vec![0u8; w * h * 3];
    {
        let root = BitMapBackend::with_buffer(&mut base, (WIDTH, HEIGHT)).into_drawing_area();
        draw_static(&root, scene)?;
        root.present().map_err(draw_err)?;
    }
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, WIDTH as u16, HEIGHT as u16, &flat)
            .map_err(|e| anyhow!("encoding the GIF: {e}"))?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| anyhow!("encoding the GIF: {e}"))?;
        let delay = delays(frames.times.len(), frame_seconds);
        // the previous frame's pixels (RGB) and palette indices
        let mut prev: Option<(Vec<u8>, Vec<u8>)> = None;
        let mut buf = base.clone();
        for i in 0..frames.times.len() {
            buf.copy_from_slice(&base);
            {
                let root =
                    BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
                draw_frame(&root, scene, frames, i)?;
                root.present().map_err(draw_err)?;
            }
            // after the first frame only the changed pixels (the rest transparent, kept); only
            // those are looked up in the palette
            let (idx, pixels) = match &prev {
                None => {
                    let idx: Vec<u8> = buf
                        .chunks_exact(3)
                        .map(|p| index_of([p[0], p[1], p[2]]))
                        .collect();
                    (idx.clone(), idx)
                }
                Some((prev_rgb, prev_idx)) => {
                    let mut idx = prev_idx.clone();
                    let mut pixels = vec![0u8; idx.len()];
                    for (k, (p, q)) in buf
                        .chunks_exact(3)
                        .zip(prev_rgb.chunks_exact(3))
                        .enumerate()
                    {
                        if p != q {
                            let c = index_of([p[0], p[1], p[2]]);
                            if c != prev_idx[k] {
                                pixels[k] = c;
                            }
                            idx[k] = c;
                        }
                    }
                    (idx, pixels)
                }
            };
            let frame = gif::Frame {
                width: WIDTH as u16,
                height: HEIGHT as u16,
                delay: delay[i],
                dispose: gif::DisposalMethod::Keep,
                transparent: Some(0),
                buffer: std::borrow::Cow::Owned(pixels),
                ..Default::default()
            };
            enc.write_frame(&frame)
                .map_err(|e| anyhow!("encoding the GIF: {e}"))?;
            prev = Some((buf.clone(), idx));
        }
        enc.into_inner()
            .map_err(|e| anyhow!("encoding the GIF: {e}"))?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::super::scene::diverging;
    use super::*;

    /// Where strain level `level` sits in [`palette`].
    fn level_index(level: i32) -> u8 {
        (1 + GREYS as i32 + HALF + level) as u8
    }

    #[test]
    fn colour_map_is_diverging_and_symmetric_in_shape() {
        assert_eq!(diverging(0.0), [255, 255, 255]);
        let (b, r) = (diverging(-1.0), diverging(1.0));
        assert!(b[2] > b[0], "contracted is blue: {b:?}");
        assert!(r[0] > r[2], "extended is red: {r:?}");
        assert_eq!(palette().len(), 1 + GREYS + (2 * HALF + 1) as usize);
        assert!(palette().len() <= 256);
        assert_eq!(palette()[level_index(0) as usize], [255, 255, 255]);
        assert_eq!(palette()[level_index(-HALF) as usize], b);
    }

    #[test]
    fn delays_keep_the_total() {
        let d = delays(48, 2.0 / 48.0);
        assert_eq!(d.iter().map(|&x| x as u32).sum::<u32>(), 200);
        assert!(d.iter().all(|&x| x == 4 || x == 5));
    }
}
