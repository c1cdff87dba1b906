//! Where nodes start: the cuts transitions make in their clips, and the spacing between them.

use super::candidate::TransitionCandidate;
use std::collections::BTreeSet;

/// The cuts of every clip: global frames where a node starts, plus each clip's end.
///
/// A transition cuts its source clip before `source` (the walk leaves after `source − 1`) and
/// its target clip after `target` (the walk goes on at `target + 1`). Transitions are placed
/// best first; one whose cuts do not coincide with existing cuts and fall closer than
/// `spacing` frames to one (clip ends included) is dropped, as a near-duplicate of a better
/// one or as leaving a piece too short to play.
pub(super) struct Cuts<'a> {
    starts: &'a [usize],
    spacing: usize,
    /// Whether a node starts at each global frame (clip starts and ends included).
    cut: Vec<bool>,
}

impl<'a> Cuts<'a> {
    pub(super) fn new(starts: &'a [usize], spacing: usize) -> Self {
        let mut cut = vec![false; starts[starts.len() - 1] + 1];
        for &s in starts {
            cut[s] = true;
        }
        Self {
            starts,
            spacing: spacing.max(1),
            cut,
        }
    }

    /// The fewest frames between two cuts of a clip.
    pub(super) fn spacing(&self) -> usize {
        self.spacing
    }

    pub(super) fn clip_of(&self, f: usize) -> usize {
        super::clip_of(self.starts, f)
    }

    /// The cuts within `spacing` of `c` (excluding `c`), as offsets.
    pub(super) fn near(&self, c: usize) -> impl Iterator<Item = isize> + '_ {
        let lo = c.saturating_sub(self.spacing - 1);
        let hi = (c + self.spacing).min(self.cut.len());
        (lo..hi)
            .filter(move |&e| e != c && self.cut[e])
            .map(move |e| e as isize - c as isize)
    }

    /// Whether a node starts at global frame `f` (clip starts and ends are cuts).
    pub(super) fn is_cut(&self, f: usize) -> bool {
        self.cut[f]
    }

    pub(super) fn free(&self, c: usize) -> bool {
        self.cut[c] || self.near(c).next().is_none()
    }

    pub(super) fn fits(&self, t: &TransitionCandidate) -> bool {
        let (cs, ct) = (self.clip_of(t.source), self.clip_of(t.target));
        let (sc, tc) = (t.source, t.target + 1);
        // The walk must have a piece to leave from and one to enter.
        sc > self.starts[cs]
            && tc < self.starts[ct + 1]
            && self.free(sc)
            && self.free(tc)
            && (cs != ct || sc == tc || sc.abs_diff(tc) >= self.spacing)
    }

    /// Shifts (in frames) that would put one of `t`'s cuts exactly on an existing cut within
    /// the spacing, smallest first (at most four).
    pub(super) fn snaps(&self, t: &TransitionCandidate) -> Vec<isize> {
        let mut out: Vec<isize> = self.near(t.source).chain(self.near(t.target + 1)).collect();
        out.sort_by_key(|d| d.abs());
        out.dedup();
        out.truncate(4);
        out
    }

    pub(super) fn insert(&mut self, t: &TransitionCandidate) {
        self.cut[t.source] = true;
        self.cut[t.target + 1] = true;
    }

    pub(super) fn into_sets(self) -> Vec<BTreeSet<usize>> {
        self.sets()
    }

    /// The cuts so far, as [`Cuts::into_sets`] gives them.
    pub(super) fn sets(&self) -> Vec<BTreeSet<usize>> {
        (0..self.starts.len() - 1)
            .map(|c| {
                (self.starts[c]..=self.starts[c + 1])
                    .filter(|&f| self.cut[f])
                    .collect()
            })
            .collect()
    }
}
