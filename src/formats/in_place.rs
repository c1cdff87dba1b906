//! Root travel from the feet, for clips made in place (as game files deliver most of them). Game packs' walks and runs mostly keep
//! the hips over the origin: the feet step backwards under a body that never moves. Such a
//! clip, played as it is, slides on the spot. While a foot is planted it carries the body: in
//! the clip it moves back under the body at the speed the body would move forward, so the
//! body's ground velocity is the planted feet's ground velocity, reversed (averaged while both
//! are planted, held through a flight phase of a run, eased over a few frames where one plant
//! hands over to the next). A plant is a toe as low as [`crate::motion::detect_contacts`] has it and
//! moving backwards with the low toes on the whole. The travel is in the
//! clip's own metres; the root's height and rotation are left as they are.

use crate::clip::Clip;
use crate::skeleton::{Foot, JointTransforms, Skeleton, forward_kinematics};
use crate::stats::quantile;
use glam::{Quat, Vec3};

/// A toe this high (m) above the lowest it gets in the clip can be planted: the height of
/// [`crate::motion::detect_contacts`]'s "low and slow" rule (which this stage cannot import).
pub(crate) const CONTACT_HEIGHT: f32 = 0.06;

/// Below this mean ground speed (m/s) a clip's root does not travel: the clip is in place.
pub const IN_PLACE_SPEED: f64 = 0.05;

/// The toe speed (m/s) above which a low toe counts as moving, in the clip made in place.
const MOVING: f32 = 0.3;

/// The least share of low toe steps that move for the feet to carry the body: in place, a
/// planted toe always moves (at the body's speed), a standing one does not.
const MOVING_SHARE: f64 = 1.0 / 3.0;

/// Frames each side over which the body's velocity is averaged (at 30 fps, 0.1 s each side):
/// a plant handing over to the next changes it in steps otherwise.
const EASE: f64 = 0.1;

/// The mean ground speed (m/s) of a clip's root: its path length on the ground over its
/// duration.
pub fn root_ground_speed(clip: &Clip) -> f64 {
    let roots = clip.roots();
    let path: f64 = roots
        .windows(2)
        .map(|w| f64::from((w[1] - w[0]).with_y(0.0).length()))
        .sum();
    let seconds = roots.len().saturating_sub(1) as f64 / clip.fps;
    if seconds > 0.0 { path / seconds } else { 0.0 }
}

/// Gives an in-place `clip` the ground travel its planted feet imply (see the module
/// documentation): its root's ground path moves under the body as the feet carry it. Returns
/// the mean ground speed given (m/s), or `None` when the skeleton has no feet to read.
pub fn travel_from_feet(skeleton: &Skeleton, clip: &mut Clip) -> Option<f64> {
    let feet = Foot::find(skeleton);
    if feet.is_empty() || clip.frame_count() < 2 {
        return None;
    }
    let frames = clip.frame_count();
    let fps = clip.fps as f32;
    let mut fk = JointTransforms::with_joints(skeleton.joint_count());
    let mut toes = Vec::with_capacity(frames * feet.len());
    // Toe steps are read in the body's own heading frame (its root's yaw taken out), so a
    // clip that turns in place still has one "backwards".
    let mut heading = Vec::with_capacity(frames);
    for f in 0..frames {
        forward_kinematics(skeleton, &clip.pose(f), &mut fk);
        toes.extend(feet.iter().map(|foot| fk.positions[foot.toes + 1]));
        let forward = fk.rotations[0] * Vec3::Z;
        heading.push(Quat::from_rotation_y(forward.x.atan2(forward.z)));
    }
    let n = feet.len();
    // A small figure's plants are as much lower and slower as it is smaller.
    let size = crate::skeleton::body_size(skeleton);
    let (contact_height, moving) = (CONTACT_HEIGHT * size, MOVING * size);
    let ground: Vec<f32> = (0..n)
        .map(|k| {
            (0..frames)
                .map(|f| toes[f * n + k].y)
                .fold(f32::INFINITY, f32::min)
        })
        .collect();
    let low = |f: usize, k: usize| {
        toes[f * n + k].y - ground[k] < contact_height
            && toes[(f + 1) * n + k].y - ground[k] < contact_height
    };
    let toe_step = |f: usize, k: usize| {
        heading[f].inverse() * (toes[(f + 1) * n + k] - toes[f * n + k]).with_y(0.0)
    };
    // Backwards: the way most moving low toe steps go (the median on each axis). A planted
    // toe moves back under the body; a swinging one is low only at lift-off and strike; a
    // standing one (an idle, the end of a stop) does not move and says nothing.
    let mut low_steps = 0usize;
    let (mut xs, mut zs): (Vec<f32>, Vec<f32>) = (0..frames - 1)
        .flat_map(|f| (0..n).filter(move |&k| low(f, k)).map(move |k| (f, k)))
        .map(|(f, k)| toe_step(f, k))
        .filter(|s| {
            low_steps += 1;
            s.length() * fps > moving
        })
        .map(|s| (s.x, s.z))
        .unzip();
    if (xs.len() as f64) < MOVING_SHARE * low_steps as f64 {
        // Most low toes stand still: an idle (its shuffles and sways carry nobody anywhere).
        return Some(root_ground_speed(clip));
    }
    let (Some(x), Some(z)) = (quantile(&mut xs, 0.5), quantile(&mut zs, 0.5)) else {
        return Some(root_ground_speed(clip));
    };
    let back = Vec3::new(x, 0.0, z);
    if back.length() * fps < IN_PLACE_SPEED as f32 * size {
        // The low toes go nowhere on the whole: the feet do not carry the body (an idle).
        return Some(root_ground_speed(clip));
    }
    let back = back.normalize();
    // Each plant (a run of frames whose toe is low and moving backwards) carries the body at
    // one step, the median of its middle half: at strike and lift-off the toe still moves in
    // the capture, and its step there is short of the body's.
    let mut sum = vec![Vec3::ZERO; frames - 1];
    let mut count = vec![0.0f32; frames - 1];
    for k in 0..n {
        let planted = |f: usize| low(f, k) && toe_step(f, k).dot(back) > 0.0;
        let mut f = 0;
        while f < frames - 1 {
            if !planted(f) {
                f += 1;
                continue;
            }
            let start = f;
            while f < frames - 1 && planted(f) {
                f += 1;
            }
            let run = start..f;
            let len = run.len();
            let mut middle: Vec<Vec3> = (start + len / 4..start + (3 * len).div_ceil(4))
                .map(|g| -toe_step(g, k))
                .collect();
            middle.sort_by(|a, b| a.dot(-back).total_cmp(&b.dot(-back)));
            let step = middle[middle.len() / 2];
            for g in run {
                sum[g] += step;
                count[g] += 1.0;
            }
        }
    }
    let known: Vec<Option<Vec3>> = sum
        .iter()
        .zip(&count)
        .map(|(s, &c)| (c > 0.0).then(|| *s / c))
        .collect();
    // Between plants (a run's flight), the steps either side interpolated; before the first
    // plant and after the last, the nearest.
    let marks: Vec<usize> = (0..known.len()).filter(|&f| known[f].is_some()).collect();
    if marks.is_empty() {
        return Some(root_ground_speed(clip));
    }
    let steps: Vec<Vec3> = (0..known.len())
        .map(|f| {
            let body = match marks.binary_search(&f) {
                Ok(_) => known[f].expect("marked"),
                Err(0) => known[marks[0]].expect("marked"),
                Err(i) if i == marks.len() => known[marks[i - 1]].expect("marked"),
                Err(i) => {
                    let (a, b) = (marks[i - 1], marks[i]);
                    let u = (f - a) as f32 / (b - a) as f32;
                    known[a].expect("marked").lerp(known[b].expect("marked"), u)
                }
            };
            heading[f] * body
        })
        .collect();
    let reach = ((EASE * clip.fps).round() as usize).max(1);
    let eased: Vec<Vec3> = (0..steps.len())
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(reach), (i + reach).min(steps.len() - 1));
            steps[lo..=hi].iter().sum::<Vec3>() / (hi - lo + 1) as f32
        })
        .collect();
    let mut travel = Vec3::ZERO;
    let roots = clip.roots_mut();
    for (f, s) in eased.iter().enumerate() {
        travel += *s;
        roots[f + 1] += travel;
    }
    Some(root_ground_speed(clip))
}
