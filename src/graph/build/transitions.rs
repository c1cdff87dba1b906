//! Transition points (Kovar et al. 2002 §3.2): local minima of the windowed distance matrix
//! below a threshold, refined in f64, best first, each kept where its cuts fit the ones already
//! placed.

use super::super::features::Features;
use super::super::layout::WindowLayout;
use super::super::metric::Metric;
use super::super::stream::{Screen, sample_every, stream};
use super::super::{BuildReport, GraphError, GraphParams, SMALL_CLIP_SET, Threshold};
use super::bridges;
use super::candidate::{TransitionCandidate, pair};
use super::coarse::Coarse;
use super::control::Control;
use super::cuts::Cuts;
use super::pace::Pace;
use super::refine::{Refiner, descend, descend_all};
use crate::graph::stream::LocalMinimum;
use crate::ground::Alignment;
use crate::stats::quantile;
use std::collections::BTreeSet;

/// How far above the threshold (as a share of it) a coarse minimum's estimate may lie and
/// still be refined at full rate.
const COARSE_SLACK: f64 = 0.2;

/// Minima whose descents run at once (a few milliseconds of work on each thread).
const DESCENT_BATCH: usize = 4096;

/// Cuts of every clip and the transitions kept, in transition-point mode.
pub(super) fn transition_points(
    features: &Features,
    layout: &WindowLayout,
    params: &GraphParams,
    starts: &[usize],
    coarse_step: usize,
    report: &mut BuildReport,
    control: &mut Control,
) -> Result<(Vec<BTreeSet<usize>>, Vec<TransitionCandidate>), GraphError> {
    let k = params.window;
    let threads = control.threads;
    // The stream is most of the work on CMU-sized databases; on large ones placing the
    // minima takes a good share too, and each stage reports its own progress.
    let (build_from, build_len) = (0.05, 0.9);
    let at = |share: f32| build_from + build_len * share;
    // The builder takes strict f32 minima (each refined to the true minimum of its
    // basin); the rounding-tolerant screen that also catches the few minima f32 noise
    // hides (`exhaustive`) costs more refinement than its extra transitions are worth.
    // Coarse-to-fine (`coarse.rs`): the stream runs on every `coarse_step`-th frame and its
    // minima are carried back to full rate, where the descents find the true minima.
    let coarse = (coarse_step > 1).then(|| Coarse::new(features, layout, coarse_step));
    let (search, search_layout) = match &coarse {
        Some(c) => (&c.features, &c.layout),
        None => (features, layout),
    };
    let cap = if params.exhaustive {
        screen_cap(search, params.metric, search_layout, params.threshold)
    } else {
        f32::NEG_INFINITY
    };
    // The distance sample reads as many cells per second of motion as a full-rate stream
    // would, so the quantile threshold is estimated as finely.
    let screen = Screen {
        cap,
        sample_every: (sample_every(layout.n) / coarse_step).max(1),
        row_cap: params.minima_per_row.unwrap_or(usize::MAX).max(1),
        cancel: Some(control.cancel_flag()),
        memory: control.stream_memory,
        tile: None,
    };
    control.stage(at(0.0), at(0.7));
    let found = stream(
        search,
        params.metric,
        search_layout,
        screen,
        threads,
        &mut |p| control.within(p),
        None,
    );
    control.check()?;
    if found.cells == 0 {
        // Nothing to take a quantile of, and no minimum: say which setting left nothing to
        // compare rather than report a threshold of NaN.
        return Err(GraphError::InvalidParams {
            param: if coarse.is_some() {
                "search_frames"
            } else {
                "window"
            },
            reason: if coarse.is_some() {
                format!(
                    "searching every {coarse_step}th frame leaves no pair of {}-frame windows to compare ({} of {} frames searched); search more frames (a higher search_frames or coarse rate)",
                    search_layout.k, search_layout.n, layout.n
                )
            } else {
                format!(
                    "no pair of {k}-frame windows can be compared (clips too short for the window and the gap between compared windows)"
                )
            },
        });
    }
    report.pairs_compared = found.cells;
    report.local_minima = found.minima.len();
    let mut all_minima = found.minima;
    if let Some(c) = &coarse {
        // Mapped in place: on large databases the minima are the largest vector of the build.
        all_minima.retain_mut(|m| match c.to_full(m, layout) {
            Some(full) => {
                *m = full;
                true
            }
            None => false,
        });
    }
    let coarse = coarse.is_some();
    let threshold = threshold_value(params.threshold, found.samples)?;
    report.threshold = threshold;
    // Best first by the f32 value; a minimum is refined in f64 only when one of its
    // two transitions could still be placed (most are near-duplicates of better ones).
    // A coarse minimum's value is a Riemann estimate at a cell near the true minimum: a wider
    // margin lets the descent decide.
    let slack = threshold * if coarse { COARSE_SLACK } else { 0.01 };
    let pace = if params.pace_threshold {
        Pace::new(features)
    } else {
        Pace::none(features.n)
    };
    // The threshold of a pair, relative to how fast its motion changes (`pace.rs`).
    let limit = |a: usize, b: usize| threshold * pace.scale(a, b);
    let relative = |m: &LocalMinimum| m.d as f64 / pace.scale(m.a as usize, m.b as usize);
    let best = all_minima
        .iter()
        .map(|m| m.d as f64)
        .fold(f64::INFINITY, f64::min);
    // One pass sorts the minima into candidates and possible bridges; the rest (most of them
    // on large databases) are dropped before anything else is allocated.
    let bridge_cap = params
        .bridge_cap
        .filter(|f| f.is_finite() && *f > 1.0)
        .map(|f| threshold * f);
    // Filtered in place (the candidates are most of the minima); the possible bridges move out
    // (on a small clip set, those above the cap too: `bridges::join_lost_clips`).
    let small = starts.len() - 1 <= SMALL_CLIP_SET;
    let (mut above, mut beyond) = (Vec::new(), Vec::new());
    let mut minima = all_minima;
    let mut sort = |m: &LocalMinimum, r: f64| match bridge_cap {
        Some(cap) if r <= cap * 1.01 => above.push(*m),
        Some(_) if small => beyond.push(*m),
        _ => {}
    };
    minima.retain(|m| {
        let r = relative(m);
        if r <= threshold + slack {
            return true;
        }
        sort(m, r);
        false
    });
    // A small clip set's loops (a game pack's walk cycle, an idle): each short clip's last
    // window against its first is a candidate even where the valley has no local minimum, so
    // a clip of one cycle transitions back into itself.
    if small {
        for m in clip_loops(features, params, layout, starts) {
            let r = relative(&m);
            if r <= threshold + slack {
                minima.push(m);
            } else {
                sort(&m, r);
            }
        }
    }
    minima.shrink_to_fit();
    if coarse {
        control.stage(at(0.7), at(0.75));
        minima = settle_coarse(features, params.metric, layout, minima, control)?;
    }
    control.stage(at(0.75), at(0.95));
    // Strict f32 minima first, best first (relative to their own threshold); then the cells
    // that only rounding keeps from being minima, which matter only where the strict ones
    // left room.
    minima.sort_by(|x, y| {
        y.strict
            .cmp(&x.strict)
            .then(relative(x).total_cmp(&relative(y)))
    });
    report.candidates = 2 * minima.len();
    let spacing = params.min_node.unwrap_or(k / 4);
    let mut cuts = Cuts::new(starts, spacing);
    let mut refiner = Refiner::new(features, params.metric);
    let mut kept = Vec::new();
    let could_place = |cuts: &Cuts, m: &LocalMinimum| {
        pair(m.a as usize, m.b as usize, k, 0.0, Alignment::IDENTITY)
            .iter()
            .any(|t| cuts.fits(t))
    };
    // In batches: the descents of a batch's minima that could still be placed run on every
    // thread at once; placing them stays in order, best first.
    let batches = minima.len().div_ceil(DESCENT_BATCH).max(1);
    for (i, batch) in minima.chunks(DESCENT_BATCH).enumerate() {
        control.within(i as f32 / batches as f32);
        control.check()?;
        let todo: Vec<LocalMinimum> = batch
            .iter()
            .filter(|m| could_place(&cuts, m) && !refiner.near_found(m))
            .copied()
            .collect();
        let mut descents = todo
            .iter()
            .map(|m| (m.a, m.b))
            .zip(descend_all(features, params.metric, layout, &todo, threads))
            .peekable();
        for m in batch {
            let done = descents.next_if(|((a, b), _)| (*a, *b) == (m.a, m.b));
            if !could_place(&cuts, m) || refiner.near_found(m) {
                continue;
            }
            // A minimum that could not be placed when its batch began may fit now (rare).
            let found = match done {
                Some((_, found)) => found,
                None => descend(features, params.metric, layout, m),
            };
            let (a, b) = (m.a as usize, m.b as usize);
            let Some((a, b, d, al)) = refiner.accept(found, limit(a, b)) else {
                continue;
            };
            for (side, t) in pair(a, b, k, d, al).into_iter().enumerate() {
                if cuts.fits(&t) {
                    cuts.insert(&t);
                    kept.push(t);
                    continue;
                }
                // Snap: slide the window pair along its diagonal so a cut lands on an
                // existing cut nearby, if the shifted pair is still under the threshold.
                for delta in cuts.snaps(&t) {
                    let (sa, sb) = (a as isize + delta, b as isize + delta);
                    if sa < 0 || sb < 0 || !layout.comparable(sa as usize, sb as usize) {
                        continue;
                    }
                    let (sa, sb) = (sa as usize, sb as usize);
                    let (sd, sal) = refiner.exact(sa, sb);
                    let mut shifted = pair(sa, sb, k, sd, sal)[side];
                    shifted.shift = delta as i32;
                    if sd <= limit(sa, sb) && cuts.fits(&shifted) {
                        cuts.insert(&shifted);
                        kept.push(shifted);
                        report.snapped += 1;
                        break;
                    }
                }
            }
        }
    }
    if kept.is_empty() {
        return Err(GraphError::NoTransitions { threshold, best });
    }
    report.pruned_close = report.candidates - kept.len();
    control.stage(at(0.95), at(1.0));
    if let Some(cap) = bridge_cap {
        above.sort_by(|x, y| relative(x).total_cmp(&relative(y)));
        let mut build = bridges::Bridging {
            starts,
            k,
            layout,
            cuts: &mut cuts,
            refiner: &mut refiner,
            kept: &mut kept,
        };
        report.bridges = bridges::add_bridges(&mut build, &above, &|a, b| cap * pace.scale(a, b));
        if small {
            beyond.extend_from_slice(&above);
            beyond.sort_by(|x, y| relative(x).total_cmp(&relative(y)));
            report.bridges += bridges::join_lost_clips(&mut build, &beyond);
        }
    }
    Ok((cuts.into_sets(), kept))
}

pub(super) fn threshold_value(t: Threshold, mut samples: Vec<f32>) -> Result<f64, GraphError> {
    match t {
        Threshold::Absolute(v) => Ok(v),
        Threshold::Quantile(q) => {
            samples.retain(|v| v.is_finite());
            if samples.is_empty() {
                return Err(GraphError::NoTransitions {
                    threshold: f64::NAN,
                    best: f64::INFINITY,
                });
            }
            // Non-empty after the check above.
            Ok(quantile(&mut samples, q).unwrap_or(f32::INFINITY) as f64)
        }
    }
}

/// Below what f32 value streamed cells are screened with the rounding tolerance: about twice
/// the threshold, estimated for quantile thresholds from exact distances on a coarse grid.
fn screen_cap(f: &Features, metric: Metric, layout: &WindowLayout, t: Threshold) -> f32 {
    let q = match t {
        Threshold::Absolute(v) => return (2.0 * v + 1e-5) as f32,
        Threshold::Quantile(q) => q,
    };
    let n = layout.n;
    let step = (n / 90).max(1);
    let mut values = Vec::new();
    for a in (0..n).step_by(step) {
        for b in ((a + step / 2)..n).step_by(step) {
            if layout.comparable(a, b) {
                values.push(f.exact(metric, a, b).0);
            }
        }
    }
    if values.is_empty() {
        return f32::INFINITY;
    }
    values.sort_by(f64::total_cmp);
    // A generous upper estimate: the quantile a few grid samples higher, doubled.
    let i = (((values.len() - 1) as f64 * q).ceil() as usize + 3).min(values.len() - 1);
    (2.0 * values[i] + 1e-5) as f32
}

/// The full-rate minima of coarse candidates, found by descent on every thread, each once,
/// with exact costs: they are then placed best first by their true costs, as the full-rate
/// search places its own (by the coarse estimates, a worse transition would often take the
/// cut a better one needs). In batches, so progress and cancellation reach inside the stage
/// and only a batch's descents are held at once.
fn settle_coarse(
    features: &Features,
    metric: Metric,
    layout: &WindowLayout,
    mut minima: Vec<LocalMinimum>,
    control: &mut Control,
) -> Result<Vec<LocalMinimum>, GraphError> {
    // Settled in place: each batch's results are written over minima already read.
    let mut settled = 0;
    let batches = minima.len().div_ceil(DESCENT_BATCH).max(1);
    for i in 0..batches {
        control.within(i as f32 / batches as f32);
        control.check()?;
        let batch = i * DESCENT_BATCH..((i + 1) * DESCENT_BATCH).min(minima.len());
        let found = descend_all(
            features,
            metric,
            layout,
            &minima[batch.clone()],
            control.threads,
        );
        for (j, found) in batch.zip(found) {
            let Some((a, b, d, _)) = found else { continue };
            minima[settled] = LocalMinimum {
                a: a as u32,
                b: b as u32,
                d: d as f32,
                // Exact now: no further descent.
                margin: f32::INFINITY,
                approximate: false,
                ..minima[j]
            };
            settled += 1;
        }
    }
    minima.truncate(settled);
    minima.sort_unstable_by_key(|m| (m.a, m.b));
    minima.dedup_by_key(|m| (m.a, m.b));
    Ok(minima)
}

/// A clip shorter than this many windows holds about one cycle of its motion (a game pack's
/// walk loop of 1 s at 30 fps is under 4): nothing in it repeats, so the distance matrix has
/// no minimum between its cycles, and only its end against its start makes it loop. Longer
/// clips find their own loops; forcing theirs (the bundled sample's 6–8 s clips, whose ends
/// are other motions than their starts) only adds costly bridges (p99 joint acceleration of a
/// random walk on the sample 1.2x the clips' with them).
const LOOP_WINDOWS: usize = 6;

/// The window pair of each short clip's first and last window, as a minimum of the distance
/// matrix (exact, so no descent moves it), where the two can be compared.
fn clip_loops(
    features: &Features,
    params: &GraphParams,
    layout: &WindowLayout,
    starts: &[usize],
) -> Vec<LocalMinimum> {
    let k = params.window;
    starts
        .windows(2)
        .filter_map(|w| {
            let (a, b) = (w[0], w[1].checked_sub(k)?);
            let short = w[1] - w[0] < LOOP_WINDOWS * k;
            (short && b > a && layout.comparable(a, b)).then(|| {
                let (d, _) = features.exact(params.metric, a, b);
                LocalMinimum {
                    a: a as u32,
                    b: b as u32,
                    d: d as f32,
                    margin: f32::INFINITY,
                    strict: true,
                    approximate: false,
                }
            })
        })
        .collect()
}
