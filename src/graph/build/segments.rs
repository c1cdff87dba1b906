//! The segment graph: clips cut into pieces of a fixed length, each piece's end joined to the
//! starts of the pieces most like it.

use super::super::features::Features;
use super::super::{GraphError, GraphParams, Threshold};
use super::candidate::TransitionCandidate;
use crate::stats::quantile;
use std::collections::{BTreeSet, HashMap};

/// Pairs of segments compared.
pub(super) fn segment_pairs(cuts: &[BTreeSet<usize>]) -> u64 {
    let m: u64 = cuts.iter().map(|c| c.len() as u64 - 1).sum();
    m * m.saturating_sub(1)
}

/// Segment cuts, kept transitions, the threshold, and how many were beyond the per-node cap.
pub(super) type SegmentCandidates = (Vec<BTreeSet<usize>>, Vec<TransitionCandidate>, f64, usize);

/// Segment mode: segment cuts, and the cheapest transitions under the threshold per segment.
pub(super) fn segment_candidates(
    f: &Features,
    params: &GraphParams,
    starts: &[usize],
    progress: &mut dyn FnMut(f32),
) -> Result<SegmentCandidates, GraphError> {
    let (len, w) = (params.segment, params.window);
    let clips = starts.len() - 1;
    let mut cuts = Vec::with_capacity(clips);
    let mut segments: Vec<(usize, usize, usize)> = Vec::new(); // (clip, start, end exclusive)
    for c in 0..clips {
        let (a, b) = (starts[c], starts[c + 1]);
        let mut set = BTreeSet::from([a, b]);
        if b - a >= 2 * w {
            let count = ((b - a) / len).max(1);
            for s in 0..count {
                let lo = a + s * len;
                let hi = if s + 1 == count { b } else { lo + len };
                set.insert(lo);
                segments.push((c, lo, hi));
            }
        }
        cuts.push(set);
    }
    let m = segments.len();
    let mut all = Vec::with_capacity(m * m);
    for (i, &(ci, _, ei)) in segments.iter().enumerate() {
        if i % 16 == 0 {
            progress(0.05 + 0.9 * i as f32 / m as f32);
        }
        for (j, &(cj, sj, _)) in segments.iter().enumerate() {
            let continuation = ci == cj && sj == ei;
            if i == j || continuation {
                continue;
            }
            let (cost, alignment) = f.exact(params.metric, ei - w, sj);
            all.push((i, cost, ei - w, sj + w - 1, alignment));
        }
    }
    let threshold = match params.threshold {
        Threshold::Absolute(v) => v,
        Threshold::Quantile(q) => {
            let mut costs: Vec<f64> = all.iter().map(|x| x.1).collect();
            if costs.is_empty() {
                return Err(GraphError::NoTransitions {
                    threshold: f64::NAN,
                    best: f64::INFINITY,
                });
            }
            quantile(&mut costs, q).expect("costs is not empty")
        }
    };
    let best = all.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    all.retain(|x| x.1 <= threshold);
    if all.is_empty() {
        return Err(GraphError::NoTransitions { threshold, best });
    }
    all.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)));
    let mut kept = Vec::new();
    let mut pruned = 0;
    let mut per: HashMap<usize, usize> = HashMap::new();
    for (i, cost, source, target, alignment) in all {
        let n = per.entry(i).or_default();
        if *n < params.max_transitions_per_node {
            *n += 1;
            kept.push(TransitionCandidate {
                source,
                target,
                cost,
                alignment,
                shift: 0,
                bridge: false,
            });
        } else {
            pruned += 1;
        }
    }
    Ok((cuts, kept, threshold, pruned))
}
