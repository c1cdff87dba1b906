//! A foot off its hold on its way ([`super::foot_lock`]): the arc it steps on, and over the
//! ground rather than through it.
//!
//! A held foot that steps after the motion (or is released away from it) travels from where
//! it was shown to where the motion has it, rising and falling on a half-sine arc. Straight
//! across, its way can pass through higher ground: on a flight of 15 cm steps a foot held
//! with its toe at a riser's foot, stepping to the step above, went 7.1 cm into the riser
//! (CMU 16 on a player's stick, `tests/runtime_feet.rs`). A foot steps up as people do: it
//! lifts, then goes across.

use glam::Vec3;

/// A stepping foot (the motion's toe gone beyond the step distance from the held one) has
/// arrived this near (pose units) …
pub(super) const STEP_ARRIVED: f32 = 0.002;
/// … and rises at most this share of its way …
const STEP_RISE: f32 = 0.3;
/// … and this high (m).
pub(super) const MAX_STEP_RISE: f32 = 0.06;

/// How high (m) a foot stepping `from` away (pose units, `k` m each) stands over its way with
/// `left` of it to go: half a sine of how far it has come, down again (0) on arriving, not a
/// step short.
pub(super) fn step_arc(from: f32, left: f32, k: f32) -> f32 {
    let done = (1.0 - (left - STEP_ARRIVED) / (from - STEP_ARRIVED)).clamp(0.0, 1.0);
    (from * STEP_RISE * k).min(MAX_STEP_RISE) * (std::f32::consts::PI * done).sin()
}

/// An offset (pose units, across the ground) under which a foot's ground is taken at the
/// motion's toe: it is about everywhere a foot swings, and asking the ground again where it
/// is shown would cost three queries a swinging foot.
const CLEAR_OFFSET: f32 = 1e-3;

/// The lowest height (world) a foot's toe end may have at `out` (x, z pose units) with none
/// of its toe end, ankle and ball (`rels` from the toe end, pose units, `k` m each) under the
/// `ground` (world heights). A foot `offset` from the motion's toe by less than
/// [`CLEAR_OFFSET`] takes `at_motion`, the same asked where the motion has it.
pub(super) fn lowest_toe(
    out: Vec3,
    offset: Vec3,
    rels: &[Vec3],
    at_motion: f32,
    k: f32,
    ground: impl Fn(Vec3) -> f32,
) -> f32 {
    if offset.x.abs() + offset.z.abs() < CLEAR_OFFSET {
        return at_motion;
    }
    rels.iter().fold(ground(out), |m, r| {
        m.max(ground(out + r.with_y(0.0)) - r.y * k)
    })
}

/// A toe `target` its leg could not reach, brought back from `wanted` across the ground
/// (`leg_limits::within_reach`, keeping its height), raised to the `ground` there (as the
/// target's heights, from a function of the point): the body gone on up a flight of steps,
/// the toe goes up a riser rather than into it (random walkers' toes went 8.1 cm into 15 cm
/// steps).
pub(super) fn up_a_riser(target: Vec3, wanted: Vec3, ground: impl Fn(Vec3) -> f32) -> Vec3 {
    if target == wanted {
        target
    } else {
        target.with_y(target.y.max(ground(target)))
    }
}

/// How fast (m/s) a foot rises to clear higher ground on its way (a 15 cm riser in 0.1 s).
const MAX_LIFT_SPEED: f32 = 3.0;

/// A foot going slower than this (pose units a second) across the ground waits where it was
/// until it clears higher ground ahead: a released foot is carried with the motion's toe as
/// it waits to be lifted, and at a riser's foot that carried it 7.6 cm into the riser. A
/// faster foot (swinging) waits only for its offset to fade.
const MAX_HELD_SPEED: f32 = 1.5;

/// Higher ground than this (m) above a foot on its way is not stepped over: a wall, or a
/// ledge no leg reaches. The foot goes on as the motion has it.
const MAX_CLIMB: f32 = 0.5;

/// Where a foot off its hold goes this frame, asked to go to `out` (its toe end; x and z pose
/// units, y world metres): `unfaded` is where it would be across the ground had its offset
/// from the motion not faded this frame, and it was at `last` a frame (`dt` seconds) ago.
/// `need` is the lowest height (world) its toe end may have there with no point of the foot
/// below the ground. A foot that would go into the ground rises there first, at most
/// [`MAX_LIFT_SPEED`] a second, and waits where it was until it clears it; a foot going
/// faster than [`MAX_HELD_SPEED`] goes on as the motion's toe does, only its offset waiting.
/// Waiting where it was, a running foot with an offset still fading stood still a frame and
/// jumped 18 cm the next.
pub(super) fn clear_of_ground(
    out: Vec3,
    unfaded: Vec3,
    last: Option<Vec3>,
    dt: f32,
    need: f32,
) -> Vec3 {
    if out.y >= need || need - out.y > MAX_CLIMB {
        return out;
    }
    let Some(last) = last.filter(|l| l.is_finite()) else {
        return out.with_y(need);
    };
    let risen = out.y.max(need.min(last.y + MAX_LIFT_SPEED * dt));
    if risen >= need {
        out.with_y(risen)
    } else if (out - last).with_y(0.0).length() <= MAX_HELD_SPEED * dt {
        Vec3::new(last.x, risen, last.z)
    } else {
        Vec3::new(unfaded.x, risen, unfaded.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step 15 cm up at x = 1.
    fn riser(p: Vec3) -> f32 {
        if p.x >= 1.0 { 0.15 } else { 0.0 }
    }

    #[test]
    fn a_foot_at_a_riser_lifts_before_it_crosses() {
        let dt = 1.0 / 60.0;
        let mut at = Vec3::new(0.99, 0.0, 0.0);
        let goal = Vec3::new(1.2, 0.15, 0.0);
        let mut frames = 0;
        while (at - goal).length() > 1e-3 && frames < 120 {
            // Asked to go a fifth of the rest of the way straight on, as an offset fades.
            let asked = at + (goal - at) * 0.2;
            let next = clear_of_ground(asked, at, Some(at), dt, riser(asked));
            assert!(next.y >= riser(next) - 1e-6, "into the riser at {next}");
            assert!(next.y - at.y <= MAX_LIFT_SPEED * dt + (asked.y - at.y).max(0.0) + 1e-6);
            at = next;
            frames += 1;
        }
        assert!(frames < 120, "the foot never arrived");
    }

    /// A swinging foot carried into a riser by the motion itself (faster than a held foot
    /// moves) keeps going with the motion's toe while it rises; only its offset waits. Held
    /// still instead, a running foot stood a frame and jumped 18 cm the next.
    #[test]
    fn a_fast_foot_at_a_riser_rises_on_with_the_motion() {
        let dt = 1.0 / 60.0;
        let last = Vec3::new(0.95, 0.0, 0.0);
        // 10 cm a frame (6 m/s) across the riser; its offset not faded would leave it 2 cm
        // behind that.
        let asked = Vec3::new(1.05, 0.0, 0.0);
        let unfaded = Vec3::new(1.03, 0.0, 0.0);
        let next = clear_of_ground(asked, unfaded, Some(last), dt, riser(asked));
        assert_eq!(next, Vec3::new(1.03, MAX_LIFT_SPEED * dt, 0.0));
        // Slow (1 cm a frame), it waits where it was, not where its offset would have it.
        let (from, asked) = (Vec3::new(0.99, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0));
        let unfaded = Vec3::new(1.01, 0.0, 0.0);
        let held = clear_of_ground(asked, unfaded, Some(from), dt, riser(asked));
        assert_eq!(held, from.with_y(MAX_LIFT_SPEED * dt));
    }

    #[test]
    fn a_toe_brought_back_across_a_riser_goes_up_it() {
        let wanted = Vec3::new(0.9, 0.0, 0.0);
        let back = Vec3::new(1.05, 0.0, 0.0);
        assert_eq!(up_a_riser(back, wanted, riser), Vec3::new(1.05, 0.15, 0.0));
        // Reached, or brought back over lower ground, it keeps its height.
        assert_eq!(up_a_riser(wanted, wanted, riser), wanted);
        let above = Vec3::new(1.05, 0.3, 0.0);
        assert_eq!(up_a_riser(above, wanted, riser), above);
    }

    #[test]
    fn a_foot_clear_of_the_ground_or_at_a_wall_goes_as_asked() {
        let asked = Vec3::new(1.1, 0.2, 0.0);
        let last = Some(Vec3::new(0.95, 0.0, 0.0));
        assert_eq!(
            clear_of_ground(asked, asked, last, 1.0 / 60.0, riser(asked)),
            asked
        );
        let wall = |p: Vec3| if p.x >= 1.0 { 2.0 } else { 0.0 };
        let low = Vec3::new(1.05, 0.0, 0.0);
        assert_eq!(clear_of_ground(low, low, last, 1.0 / 60.0, wall(low)), low);
    }
}
