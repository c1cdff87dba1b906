//! BVH states no length unit. Exporters write metres, centimetres (Bandai, Mixamo through most
//! tools), millimetres, inches, or CMU's unit (inches ÷ 0.45, which CMU's BVH conversion keeps
//! from the ASF). The guess here picks the one that makes the rest pose about as tall as a
//! standing adult in the first frame; callers can always name the scale instead.

use super::Bvh;
use super::fk::{BvhPose, bvh_forward_kinematics};

/// A length unit a BVH file may be written in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BvhUnit {
    /// Its name, as `inspect` shows it.
    pub name: &'static str,
    /// Metres per file unit.
    pub metres: f64,
}

/// The units the guess chooses among.
pub(crate) const BVH_UNITS: [BvhUnit; 5] = [
    BvhUnit {
        name: "metres",
        metres: 1.0,
    },
    BvhUnit {
        name: "centimetres",
        metres: 0.01,
    },
    BvhUnit {
        name: "millimetres",
        metres: 0.001,
    },
    BvhUnit {
        name: "inches",
        metres: 0.0254,
    },
    BvhUnit {
        name: "CMU units (inches / 0.45)",
        metres: 0.0254 / 0.45,
    },
];

/// The height the guess aims for: a standing adult's, metres.
const STANDING_HEIGHT_M: f64 = 1.7;

impl Bvh {
    /// The vertical extent (file units) of the first frame's pose: every joint and `End Site`
    /// after forward kinematics. Y is up, as in every BVH exporter we know. Not the offsets
    /// alone: exporters such as Bandai's lay bones along a local axis and put the standing
    /// pose in the channels, so the bare hierarchy is not a person standing.
    pub fn pose_height(&self) -> f64 {
        if self.frame_count() == 0 {
            return 0.0;
        }
        let mut pose = BvhPose::default();
        bvh_forward_kinematics(self, 0, &mut pose);
        let ys = pose
            .positions
            .iter()
            .chain(pose.end_sites.iter().map(|(_, p)| p))
            .map(|p| p.y);
        let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
            (lo.min(y), hi.max(y))
        });
        if hi >= lo { hi - lo } else { 0.0 }
    }

    /// The unit among those it knows (metres, centimetres, millimetres, inches, CMU units)
    /// that makes the first frame's pose closest to a standing adult's height (by ratio); `None` when that pose has no height (a single joint, a
    /// skeleton lying flat), where only a stated scale will do.
    pub fn guess_unit(&self) -> Option<BvhUnit> {
        let h = self.pose_height();
        if !(h.is_finite() && h > 0.0) {
            return None;
        }
        BVH_UNITS.iter().copied().min_by(|a, b| {
            let ra = (h * a.metres / STANDING_HEIGHT_M).ln().abs();
            let rb = (h * b.metres / STANDING_HEIGHT_M).ln().abs();
            ra.total_cmp(&rb)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::parse_bvh;

    fn standing(height: f64) -> String {
        format!(
            "HIERARCHY\nROOT Hips\n{{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nJOINT Leg\n{{\nOFFSET 0 {} 0\nCHANNELS 0\nEnd Site\n{{\nOFFSET 0 {} 0\n}}\n}}\n}}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n",
            -height * 0.5,
            height,
        )
    }

    #[test]
    fn the_guess_follows_the_standing_height() {
        for (height, unit) in [
            (1.75, "metres"),
            (172.0, "centimetres"),
            (1690.0, "millimetres"),
            (68.0, "inches"),
            (30.5, "CMU units (inches / 0.45)"),
        ] {
            let b = parse_bvh(standing(height)).unwrap();
            assert!(
                (b.pose_height() - height).abs() < 1e-9,
                "{}",
                b.pose_height()
            );
            assert_eq!(b.guess_unit().unwrap().name, unit, "height {height}");
        }
        let flat = standing(0.0);
        assert_eq!(parse_bvh(&flat).unwrap().guess_unit(), None);
    }
}
