//! The picture of the frame distance matrix (Kovar 2002, Figure 2), with transitions marked
//! (red) and bridges between otherwise separate parts of the graph (green).

use super::build::STREAM_MEMORY;
use super::features::Features;
use super::stream::{SAMPLE, Screen, stream};
use super::{EdgeKind, GraphParams, MotionGraph};
use crate::database::Database;
use crate::stats::quantile;
use std::path::Path;

/// How the heatmap is drawn.
#[derive(Debug, Clone)]
pub struct HeatmapOptions {
    /// Largest side of the image in pixels; the matrix is downsampled (each pixel shows the
    /// minimum of its block, so valleys stay visible).
    pub size: usize,
}

impl Default for HeatmapOptions {
    fn default() -> Self {
        Self { size: 1024 }
    }
}

/// Streams the windowed distance matrix of `db` (window and metric from `params`) into a PNG
/// at `out`: dark is similar, bright is different, grey lines are clip boundaries, and red
/// dots are the transitions of `graph` (both halves of the symmetric matrix).
/// Axes are window start frames of the whole database, clip after clip.
pub fn write_heatmap(
    db: &Database,
    params: &GraphParams,
    graph: Option<&MotionGraph>,
    out: &Path,
    options: &HeatmapOptions,
) -> std::io::Result<(usize, usize)> {
    let params = &params.for_database(db);
    let k = params.window;
    let (features, layout) = Features::for_params(db, params);
    let starts = db.clip_starts();
    let n = layout.n;
    let side = n.clamp(1, options.size.max(1));
    let scale = n.div_ceil(side);
    let side = n.div_ceil(scale);
    let mut img = vec![f32::INFINITY; side * side];
    let mut sink = |a: usize, b0: usize, cells: &[f32]| {
        let pa = a / scale;
        for (b, &d) in (b0..).zip(cells) {
            if d.is_finite() {
                let pb = b / scale;
                let (i, j) = (pa * side + pb, pb * side + pa);
                img[i] = img[i].min(d);
                img[j] = img[j].min(d);
            }
        }
    };
    stream(
        &features,
        params.metric,
        &layout,
        Screen {
            cap: 0.0,
            sample_every: SAMPLE,
            row_cap: usize::MAX,
            cancel: None,
            memory: STREAM_MEMORY,
            tile: None,
        },
        1,
        &mut |_| {},
        Some(&mut sink),
    );
    let mut finite: Vec<f32> = img.iter().copied().filter(|v| v.is_finite()).collect();
    let hi = quantile(&mut finite, 0.95).unwrap_or(1.0).max(1e-12);
    let mut rgb = vec![0u8; side * side * 3];
    for (p, &v) in img.iter().enumerate() {
        let c = if v.is_finite() {
            ramp((v / hi).clamp(0.0, 1.0))
        } else {
            [255, 255, 255]
        };
        rgb[p * 3..p * 3 + 3].copy_from_slice(&c);
    }
    // Clip boundaries: a faint line, so many clips do not hide the matrix.
    for &s in &starts[1..starts.len() - 1] {
        let p = s / scale;
        for q in 0..side {
            for idx in [p * side + q, q * side + p] {
                for c in &mut rgb[idx * 3..idx * 3 + 3] {
                    *c = ((*c as u16 * 3 + 150) / 4) as u8;
                }
            }
        }
    }
    if let Some(g) = graph {
        for e in g.edges.iter().filter(|e| e.kind == EdgeKind::Transition) {
            let a = starts[e.source.clip as usize] + e.source.frame as usize;
            let Some(b) =
                (starts[e.target.clip as usize] + e.target.frame as usize).checked_sub(k - 1)
            else {
                continue;
            };
            let (pa, pb) = (a / scale, b / scale);
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (y, x) = (pa as i64 + dy, pb as i64 + dx);
                    if y >= 0 && x >= 0 && (y as usize) < side && (x as usize) < side {
                        let idx = y as usize * side + x as usize;
                        // Transitions red, bridges (above the threshold) green.
                        let colour = if e.bridge {
                            [60, 255, 40]
                        } else {
                            [230, 20, 20]
                        };
                        rgb[idx * 3..idx * 3 + 3].copy_from_slice(&colour);
                    }
                }
            }
        }
    }
    let file = std::fs::File::create(out)?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), side as u32, side as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(std::io::Error::other)?;
    w.write_image_data(&rgb).map_err(std::io::Error::other)?;
    Ok((side, side))
}

/// Dark blue (similar) through teal and yellow to white (different).
fn ramp(t: f32) -> [u8; 3] {
    let stops = [
        (0.0, [8.0, 8.0, 40.0]),
        (0.35, [20.0, 110.0, 140.0]),
        (0.7, [240.0, 220.0, 60.0]),
        (1.0, [255.0, 255.0, 235.0]),
    ];
    for w in stops.windows(2) {
        let ((t0, c0), (t1, c1)) = (w[0], w[1]);
        if t <= t1 {
            let u = (t - t0) / (t1 - t0);
            return [0, 1, 2].map(|i| (c0[i] + (c1[i] - c0[i]) * u) as u8);
        }
    }
    [255, 255, 235]
}
