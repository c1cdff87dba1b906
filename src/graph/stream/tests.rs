//! The stream's result does not depend on how it is split: tiles of diagonals of any width,
//! any thread count, and the planned split of a memory budget.

use super::*;
use crate::graph::GraphParams;
use crate::graph::build::STREAM_MEMORY;
use crate::graph::features::Features;
use crate::graph::test_data::small_db;

fn features(metric: Metric) -> (Features, WindowLayout) {
    let params = GraphParams {
        metric,
        window: 16,
        ..GraphParams::default()
    };
    Features::for_params(&small_db(), &params)
}

fn screen(tile: Option<usize>) -> Screen<'static> {
    Screen {
        // Every cell under the cap is screened with the rounding tolerance, so the plateau
        // and tolerance paths are compared too.
        cap: f32::INFINITY,
        sample_every: 4,
        row_cap: 3,
        cancel: None,
        memory: STREAM_MEMORY,
        tile,
    }
}

/// A stream's result as comparable bits: minima `(a, b, d, margin, strict)`, the samples
/// sorted, the cells.
type Bits = (Vec<(u32, u32, u32, u32, bool)>, Vec<u32>, u64);

/// The minima as comparable bits, the samples sorted, the cells.
fn run(
    f: &Features,
    metric: Metric,
    layout: &WindowLayout,
    tile: Option<usize>,
    threads: usize,
) -> Bits {
    let r = stream(f, metric, layout, screen(tile), threads, &mut |_| {}, None);
    let minima = r
        .minima
        .iter()
        .map(|m| (m.a, m.b, m.d.to_bits(), m.margin.to_bits(), m.strict))
        .collect();
    let mut samples: Vec<u32> = r.samples.iter().map(|v| v.to_bits()).collect();
    samples.sort_unstable();
    (minima, samples, r.cells)
}

#[test]
fn tiles_of_any_width_give_the_untiled_result_bit_for_bit() {
    for metric in [Metric::PointCloud, Metric::JointAngle] {
        let (f, layout) = features(metric);
        let whole = run(&f, metric, &layout, None, 1);
        assert!(whole.0.len() > 100, "{metric:?}: {} minima", whole.0.len());
        assert!(whole.2 > 500_000, "{metric:?}: {} cells", whole.2);
        // 1 and 2: every row split at every diagonal; 17 and 700: tiles that end inside a
        // clip's band and inside the window's reach.
        for tile in [1, 2, 17, 700] {
            for threads in [1, 2] {
                let tiled = run(&f, metric, &layout, Some(tile), threads);
                assert_eq!(tiled.2, whole.2, "{metric:?} tile {tile}: cells");
                assert_eq!(tiled.1, whole.1, "{metric:?} tile {tile}: samples");
                assert_eq!(tiled.0, whole.0, "{metric:?} tile {tile}: minima");
            }
        }
    }
}

/// Every cell of the stream, through its row sink (`n × n`, NaN where none was streamed).
fn cells(f: &Features, metric: Metric, layout: &WindowLayout, tile: Option<usize>) -> Vec<f32> {
    let n = layout.n;
    let mut cells = vec![f32::NAN; n * n];
    let mut sink = |a: usize, b0: usize, row: &[f32]| {
        for (b, &v) in (b0..).zip(row) {
            assert!(cells[a * n + b].is_nan(), "cell ({a}, {b}) seen twice");
            cells[a * n + b] = v;
        }
    };
    stream(
        f,
        metric,
        layout,
        screen(tile),
        1,
        &mut |_| {},
        Some(&mut sink),
    );
    cells
}

#[test]
fn a_row_sink_sees_every_cell_once_in_tiles() {
    let (f, layout) = features(Metric::PointCloud);
    let n = layout.n;
    let collect = |tile: Option<usize>| cells(&f, Metric::PointCloud, &layout, tile);
    let whole = collect(None);
    let tiled = collect(Some(37));
    for a in 0..n - layout.k {
        for b in a..=n - layout.k {
            let (x, y) = (whole[a * n + b], tiled[a * n + b]);
            assert!(x.to_bits() == y.to_bits(), "cell ({a}, {b}): {x} vs {y}");
            assert_eq!(
                x.is_finite(),
                layout.comparable(a, b),
                "cell ({a}, {b}) finite but not compared, or the reverse"
            );
        }
    }
}

#[test]
fn a_memory_budget_bounds_the_threads_buffers() {
    // CMU's window at 120 fps (28 frames: 128 ring rows), three planes.
    let rows = chunk::ring_rows_of(28);
    let plan =
        |diagonals, threads, memory| TilePlan::for_shape(3, rows, diagonals, threads, memory);
    // Small databases: whole rows on every thread.
    let small = plan(17_664, 2, STREAM_MEMORY);
    assert_eq!((small.threads, small.tile), (2, 17_664));
    // 500,000 searched frames: two threads of tiles within the budget.
    let large = plan(500_000, 2, STREAM_MEMORY);
    assert_eq!(large.threads, 2);
    assert!(large.tile < 500_000 && large.tile >= MIN_TILE);
    assert!(2 * large.bytes_per_thread <= STREAM_MEMORY);
    // Sixteen threads at 64 MB: fewer threads, each at least MIN_TILE wide, within budget.
    let tight = plan(500_000, 16, 64 << 20);
    assert!(tight.threads < 16 && tight.threads >= 1 && tight.tile >= MIN_TILE);
    assert!(tight.threads * tight.bytes_per_thread <= 64 << 20);
    // A budget below one thread's narrowest tile: one thread at MIN_TILE.
    let floor = plan(500_000, 4, 1);
    assert_eq!((floor.threads, floor.tile), (1, MIN_TILE));
}

/// A held pose (frames that repeat the one before exactly): the joint-angle stream copies their
/// frame-pair costs instead of computing them, and every cell is the one computing them gives,
/// bit for bit, whole rows or tiles.
#[test]
fn held_frames_copied_in_the_joint_angle_stream_are_the_computed_cells() {
    use crate::graph::features::{JointAngleFeatures, MetricFeatures};
    let (mut f, layout) = features(Metric::JointAngle);
    let j = f.joints;
    let MetricFeatures::JointAngle(a) = &f.metric else {
        unreachable!()
    };
    let (mut rotations, mut heights, mut tilts) = (
        a.rotations.clone(),
        a.root_height.clone(),
        a.root_tilt.clone(),
    );
    // Two stretches held still: a long stand, and a short one near a tile's edge.
    for (from, to) in [(100, 400), (690, 760)] {
        for fr in from + 1..to {
            let held: Vec<_> = rotations[from * j..(from + 1) * j].to_vec();
            rotations[fr * j..(fr + 1) * j].copy_from_slice(&held);
            heights[fr] = heights[from];
            tilts[fr] = tilts[from];
        }
    }
    let held = JointAngleFeatures::new(
        j,
        rotations,
        heights,
        tilts,
        (a.height_weight, a.tilt_weight),
    );
    assert_eq!(held.repeats.iter().filter(|&&r| r).count(), 299 + 69);
    let mut computed = held.clone();
    computed.repeats.fill(false);
    f.metric = MetricFeatures::JointAngle(held);
    let mut g = f.clone();
    g.metric = MetricFeatures::JointAngle(computed);
    for tile in [None, Some(37)] {
        let copied = cells(&f, Metric::JointAngle, &layout, tile);
        let reference = cells(&g, Metric::JointAngle, &layout, tile);
        for (i, (x, y)) in copied.iter().zip(&reference).enumerate() {
            assert!(
                x.to_bits() == y.to_bits(),
                "tile {tile:?}, cell ({}, {}): {x} copied, {y} computed",
                i / layout.n,
                i % layout.n
            );
        }
    }
}
