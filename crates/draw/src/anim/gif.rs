//! GIF output: a fixed palette made from the style's colours, and frames that store only the
//! rectangle that changed since the frame before.

use std::borrow::Cow;
use std::collections::HashMap;
use std::io::Write;

use super::Animation;
use crate::{DrawError, Rgb};

/// GIF delays are whole hundredths of a second, and viewers slow delays under 0.02 s down.
pub(super) const MAX_GIF_FPS: f64 = 50.0;

pub(super) fn check_fps(fps: f64) -> Result<(), DrawError> {
    if fps > MAX_GIF_FPS {
        return Err(DrawError::InvalidOption {
            name: "fps",
            reason: format!(
                "{fps} fps is more than GIF's {MAX_GIF_FPS}: its frame delays are whole \
                 hundredths of a second and viewers slow delays under 0.02 s down"
            ),
        });
    }
    Ok(())
}

/// Delay of frame `k` in hundredths of a second, rounded so that the delays add up to the
/// exact playing time.
fn delay(k: usize, fps: f64) -> u16 {
    let at = |k: usize| (100.0 * k as f64 / fps).round();
    (at(k + 1) - at(k)).clamp(1.0, f64::from(u16::MAX)) as u16
}

/// The style's colours and blends of every pair of them (anti-aliased edges and text).
fn palette(colours: &[Rgb]) -> Vec<Rgb> {
    const LEVELS: u32 = 12;
    let mut out: Vec<Rgb> = Vec::new();
    let add = |c: Rgb, out: &mut Vec<Rgb>| {
        if !out.contains(&c) {
            out.push(c);
        }
    };
    for &c in colours {
        add(c, &mut out);
    }
    for (i, &a) in colours.iter().enumerate() {
        for &b in &colours[i + 1..] {
            for l in 1..LEVELS {
                let mix = |x: u8, y: u8| {
                    ((u32::from(x) * (LEVELS - l) + u32::from(y) * l + LEVELS / 2) / LEVELS) as u8
                };
                add(Rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2)), &mut out);
            }
        }
    }
    out.truncate(256);
    out
}

/// Maps colours to the nearest palette entry, remembering the answers.
struct Quantizer {
    palette: Vec<Rgb>,
    cache: HashMap<Rgb, u8>,
}

impl Quantizer {
    fn index(&mut self, c: Rgb) -> u8 {
        let palette = &self.palette;
        *self.cache.entry(c).or_insert_with(|| {
            let d = |p: &Rgb| {
                let f = |a: u8, b: u8| (i32::from(a) - i32::from(b)).pow(2);
                f(p.0, c.0) + f(p.1, c.1) + f(p.2, c.2)
            };
            (0..palette.len())
                .min_by_key(|&i| d(&palette[i]))
                .unwrap_or(0) as u8
        })
    }

    /// Palette indices of an RGB buffer; rows of plain background (most of them) are
    /// recognised whole.
    fn indices(&mut self, rgb: &[u8], width: usize) -> Vec<u8> {
        let background = self.palette[0];
        let plain: Vec<u8> = (0..width)
            .flat_map(|_| [background.0, background.1, background.2])
            .collect();
        let mut out = Vec::with_capacity(rgb.len() / 3);
        for row in rgb.chunks_exact(3 * width) {
            if row == plain.as_slice() {
                out.resize(out.len() + width, 0);
                continue;
            }
            // Blocks of 16 pixels of plain background are recognised whole too.
            for block in row.chunks(48) {
                if block == &plain[..block.len()] {
                    out.resize(out.len() + block.len() / 3, 0);
                    continue;
                }
                let mut last: Option<(Rgb, u8)> = None;
                for p in block.chunks_exact(3) {
                    let c = Rgb(p[0], p[1], p[2]);
                    let i = match last {
                        Some((lc, li)) if lc == c => li,
                        _ => self.index(c),
                    };
                    last = Some((c, i));
                    out.push(i);
                }
            }
        }
        out
    }
}

/// Length of the common prefix of two equally long slices (compared in blocks first).
fn common_prefix(a: &[u8], b: &[u8]) -> usize {
    let mut i = 0;
    while i + 32 <= a.len() && a[i..i + 32] == b[i..i + 32] {
        i += 32;
    }
    while i < a.len() && a[i] == b[i] {
        i += 1;
    }
    i
}

/// Length of the common suffix of two equally long slices.
fn common_suffix(a: &[u8], b: &[u8]) -> usize {
    let n = a.len();
    let mut i = 0;
    while i + 32 <= n && a[n - i - 32..n - i] == b[n - i - 32..n - i] {
        i += 32;
    }
    while i < n && a[n - 1 - i] == b[n - 1 - i] {
        i += 1;
    }
    i
}

/// The smallest rectangle `(left, top, width, height)` where `a` and `b` differ.
fn changed_rect(a: &[u8], b: &[u8], width: usize) -> Option<(usize, usize, usize, usize)> {
    let rows = a.chunks_exact(width).zip(b.chunks_exact(width));
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for (y, (ra, rb)) in rows.enumerate().filter(|(_, (ra, rb))| ra != rb) {
        let (left, right) = (common_prefix(ra, rb), common_suffix(ra, rb));
        (x0, y0, x1, y1) = (x0.min(left), y0.min(y), x1.max(width - 1 - right), y);
    }
    (x0 != usize::MAX).then(|| (x0, y0, x1 - x0 + 1, y1 - y0 + 1))
}

/// Writes every frame; returns the writer after the GIF trailer.
pub(super) fn write<W: Write>(anim: &Animation, out: W, target: &str) -> Result<W, DrawError> {
    check_fps(anim.options.fps)?;
    let fail = |e: ::gif::EncodingError| DrawError::Encode {
        target: target.to_string(),
        message: e.to_string(),
    };
    let (w, h) = (anim.options.width, anim.options.height);
    let s = &anim.options.style;
    let palette = palette(&[s.background, s.link, s.joint, s.base, s.trace, s.text]);
    let bytes: Vec<u8> = palette.iter().flat_map(|c| [c.0, c.1, c.2]).collect();
    let mut quantizer = Quantizer {
        palette,
        cache: HashMap::new(),
    };
    // Sizes are checked to be at most 16 384 px, which fits u16.
    let mut encoder = ::gif::Encoder::new(out, w as u16, h as u16, &bytes).map_err(fail)?;
    encoder.set_repeat(::gif::Repeat::Infinite).map_err(fail)?;
    let width = w as usize;
    let mut previous: Option<Vec<u8>> = None;
    for k in 0..anim.frame_count() {
        let image = super::raster::render(anim, k)?;
        let indices = quantizer.indices(image.as_raw(), width);
        let (left, top, fw, fh) = match &previous {
            None => (0, 0, width, h as usize),
            Some(prev) => changed_rect(prev, &indices, width).unwrap_or((0, 0, 1, 1)),
        };
        let mut buffer = Vec::with_capacity(fw * fh);
        for row in top..top + fh {
            buffer.extend_from_slice(&indices[row * width + left..row * width + left + fw]);
        }
        let frame = ::gif::Frame {
            delay: delay(k, anim.options.fps),
            dispose: ::gif::DisposalMethod::Keep,
            left: left as u16,
            top: top as u16,
            width: fw as u16,
            height: fh as u16,
            buffer: Cow::Owned(buffer),
            ..::gif::Frame::default()
        };
        encoder.write_frame(&frame).map_err(fail)?;
        previous = Some(indices);
    }
    encoder.into_inner().map_err(|e| DrawError::Encode {
        target: target.to_string(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_add_up_to_the_playing_time() {
        let total: u32 = (0..30).map(|k| u32::from(delay(k, 30.0))).sum();
        assert_eq!(total, 100);
        assert_eq!(delay(0, 25.0), 4);
        assert_eq!(
            (0..3).map(|k| delay(k, 30.0)).collect::<Vec<_>>(),
            [3, 4, 3]
        );
    }

    #[test]
    fn palette_holds_the_colours_and_their_blends() {
        let white = Rgb(255, 255, 255);
        let black = Rgb(0, 0, 0);
        let p = palette(&[white, black]);
        assert_eq!(&p[..2], &[white, black]);
        assert_eq!(p.len(), 2 + 11);
        let mut q = Quantizer {
            palette: p,
            cache: HashMap::new(),
        };
        assert_eq!(q.index(white), 0);
        assert_eq!(q.index(Rgb(3, 2, 1)), 1);
        let rgb = [255, 255, 255, 255, 255, 255, 0, 0, 0, 250, 250, 250];
        assert_eq!(q.indices(&rgb, 2), [0, 0, 1, 0]);
        let grey = q.indices(&[128, 128, 128], 1)[0];
        assert_eq!(q.palette[usize::from(grey)], Rgb(128, 128, 128)); // 6 of 12 levels
    }

    #[test]
    fn changed_rect_bounds_the_differences() {
        let a = vec![0u8; 20];
        let mut b = a.clone();
        b[4 + 2] = 1; // (2, 1) in a 4 × 5 image
        b[4 * 3 + 1] = 1; // (1, 3)
        assert_eq!(changed_rect(&a, &b, 4), Some((1, 1, 2, 3)));
        assert_eq!(changed_rect(&a, &a, 4), None);
        // Rows longer than the comparison blocks.
        let a = vec![7u8; 3 * 100];
        let mut b = a.clone();
        b[100 + 33] = 0; // (33, 1)
        b[100 + 70] = 0; // (70, 1)
        b[200 + 50] = 0; // (50, 2)
        assert_eq!(changed_rect(&a, &b, 100), Some((33, 1, 38, 2)));
        assert_eq!(common_prefix(&a[..100], &b[100..200]), 33);
        assert_eq!(common_suffix(&a[..100], &b[100..200]), 29);
    }
}
