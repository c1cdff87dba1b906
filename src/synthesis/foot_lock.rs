//! Feet on the ground at runtime, one character and one frame at a time: a foot the source
//! says is planted ([`super::Player::contacts`], the contact rule of [`crate::motion`]), or
//! whose toe the motion has below its floor, is held where it landed while the contact lasts
//! (stepping after the motion's where that goes too far from it), released smoothly (stepping
//! back to the motion's when released away from it), kept above its floor, and put on the
//! game's ground
//! ([`GroundSurface`]), tilted to its slope; the root's height follows the ground under it and
//! the pelvis is lowered where a leg cannot reach. The legs are solved by the two-bone IK of
//! the offline foot-skate cleanup ([`super::clean_foot_skate`]): the knee turns about its hinge,
//! never past straight, the thigh swings about the hip, the foot keeps its world rotation.
//!
//! Where the lock's target jumps (a foot planted or released, a step's edge under a swinging
//! foot), the jump is not shown: the target keeps the position it had and the difference
//! decays with a half-life, as inertialization does for a whole pose (Bollo 2018; Holden's
//! controller locks its contacts the same way, "Learned Motion Matching", Holden et al.
//! 2020).

use super::cleanup::{Chain, chain, half_turn, leg_reach, refoot, solve_chain};
pub(crate) use super::feet_step::FeetStep;
use super::feet_step::limited_tilt;
use super::foot_way::{STEP_ARRIVED, clear_of_ground, lowest_toe, step_arc, up_a_riser};
pub(crate) use super::leg_limits::drop_needed;
use super::leg_limits::{hip_frame, within_reach};
pub(crate) use super::pose_frame::PoseFrame;
use crate::skeleton::{Foot, Pose, Skeleton};
use crate::surface::{GroundPoint, GroundSurface};
use glam::{Quat, Vec2, Vec3};

/// How the runtime places characters' feet ([`crate::plugin::PlaybackConfig::feet`]; turn it
/// off for one character with [`crate::plugin::NoFootLock`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootLock {
    /// Hold planted feet where they landed (on by default). Off, a game's ground
    /// ([`crate::plugin::Ground`]) still carries the feet onto its surface.
    pub enabled: bool,
    /// Half-life (s) in which a foot's lock eases in when it plants and out when it lifts
    /// (and a jump in the ground under a swinging foot fades).
    pub blend_half_life: f32,
    /// Half-life (s) in which the character's height follows the ground under its root.
    pub body_half_life: f32,
    /// The steepest slope (radians) a planted foot is tilted to.
    pub max_tilt: f32,
    /// The most (m) the pelvis is lowered so a leg reaches the ground.
    pub max_pelvis_drop: f32,
}

impl FootLock {
    /// This frame's [`FeetStep`] (`dt` seconds) under these settings.
    pub(crate) fn step(&self, dt: f32) -> FeetStep {
        FeetStep::new(dt, self.blend_half_life, self.body_half_life, self.max_tilt)
    }
}

impl Default for FootLock {
    fn default() -> Self {
        FootLock {
            enabled: true,
            blend_half_life: 0.06,
            body_half_life: 0.12,
            max_tilt: 30f32.to_radians(),
            max_pelvis_drop: 0.3,
        }
    }
}

/// How far ahead (s) a swinging foot looks for the ground it will reach …
const LOOK_AHEAD: f32 = 0.12;
/// … and at most how far (m). A running foot swings at 6–9 m/s: looking the whole 0.12 s
/// ahead it saw two steps of a flight higher than the one it lands on and snapped up late
/// (13 cm in a frame), and it once did not look at all (beyond 1 m, taken for a jump in the
/// pose) and swung through a step's edge (12 cm into it). Measured on CMU 16's runs up 15 cm
/// steps: 0.3 m left more feet in the steps, 0.5 m and more larger steps (tests/runtime_feet.rs).
const MAX_LOOK_AHEAD: f32 = 0.4;
/// How fast (m/s) the pelvis is lowered at most.
const MAX_DROP_SPEED: f32 = 1.0;
/// How far (m, the pose's units) a held toe may be from where the motion has it: farther, it
/// steps there.
const STEP_DISTANCE: f32 = 0.2;
/// The most (radians) a held foot is turned back from the motion's heading, as its cosine and
/// sine (0.5 rad) …
const MAX_FOOT_TURN: (f32, f32) = (0.877_582_56, 0.479_425_55);
/// … and how long (m, ankle from toe across the ground) a foot must lie to have a heading.
const MIN_HEEL: f32 = 0.02;
/// A held foot also steps where its leg falls this short (m, pose units) of the hold.
const STEP_OUT_OF_REACH: f32 = 0.005;
/// A foot released farther than this (pose units) from the motion's toe steps back to it.
const RELEASE_STEP: f32 = 0.02;
/// How far (m) a released toe rises before it leaves where it was held …
const RELEASE_RISE: f32 = 0.02;
/// … or how long (s) it waits for that at most.
const RELEASE_WAIT: f32 = 0.2;
/// The lock's weight under which a foot is not tilted to the ground.
const TILT_FADE: f32 = 0.05;
/// A correction (m) smaller than this is not solved for.
const MIN_CORRECTION: f32 = 1e-5;
/// How far (m) a foot's eased target may stay below its ground.
const MAX_SINK: f32 = 0.01;
/// The most feet a character's are placed (the others are left as the motion has them).
const MAX_FEET: usize = 4;

/// One character's feet from frame to frame.
#[derive(Debug, Clone, Default)]
pub(crate) struct FeetState {
    /// Held inline, not on the heap: it is read for every character every frame, and a
    /// pointer away it cost a cache miss each.
    feet: [FootState; MAX_FEET],
    /// The character's height (world y), following the ground under its root.
    body: Option<f32>,
    /// How far the pelvis is lowered now (pose units).
    drop: f32,
    /// The last good ground height under the root.
    root_ground: Option<f32>,
    /// Whether the ground gave a bad answer (and it was said).
    warned: bool,
}

impl FeetState {
    /// Asks for the memory [`place_feet`] reads of this state for `feet` feet ahead of it
    /// ([`super::prefetch`]): the character's own fields and its feet's, not the unused ones.
    pub(crate) fn prefetch(&self, feet: usize) {
        use super::prefetch::{prefetch, prefetch_slice};
        prefetch_slice(&self.feet[..feet.min(MAX_FEET)]);
        prefetch(&self.body);
        prefetch(&self.drop);
        prefetch(&self.root_ground);
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct FootState {
    planted: bool,
    /// Where the toe was held (pose coordinates; y unused), and the tilt to the ground there
    /// (within the limit; found once, at the landing).
    lock: Vec3,
    lock_tilt: Quat,
    /// The ground height (world) the foot is carried to (its support).
    swing: Option<f32>,
    /// The target's displacement still fading after a jump (x, z in pose units, y in world m).
    offset: Vec3,
    /// The heading a planted foot is held at (a unit `(x, z)` direction; none until its foot
    /// lies flat enough to have one), and the turn about +Y it is held by: what the motion's
    /// foot would turn away from it.
    lock_heading: Option<Vec2>,
    turn: Quat,
    /// Seconds since the foot was planted or released, and the motion's toe height then.
    released: f32,
    lift_from: f32,
    /// Last frame's toe end as the motion has it (pose coordinates).
    previous_toe: Option<Vec3>,
    /// Last frame's target (as `offset`).
    last: Option<Vec3>,
    /// A held foot stepping after the motion's toe (gone beyond STEP_DISTANCE, or out of its
    /// leg's reach): how far (pose units, across the ground) it had to go when the step began;
    /// none when not stepping.
    step_from: Option<f32>,
    /// A foot released farther than RELEASE_STEP from the motion's toe: how far (as
    /// `step_from`); it rises and falls over its way back as a step does.
    release_from: Option<f32>,
    /// How much of the slope a foot is tilted to (1 planted, 0 swinging, eased).
    weight: f32,
    /// The last good ground under the toe.
    good: Option<GroundPoint>,
}

/// What [`place_feet`] was told about the ground and the frame.
pub(crate) struct GroundInput<'a> {
    pub(crate) surface: &'a dyn GroundSurface,
    /// The height used where the surface answers badly before it ever answered well (the
    /// character's own height).
    pub(crate) fallback: f32,
    /// Whether the character's height eases toward the ground under it (a game's ground), or
    /// takes it at once (the flat plane at the character's own height).
    pub(crate) smooth_body: bool,
}

/// The legs [`place_feet`] places, as the database's [`super::PoseTable`] knows them.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Legs<'a> {
    /// The feet.
    pub(crate) feet: &'a [Foot],
    /// The way each foot's knee bends ([`super::knee_side::knee_sides`]; none: either way).
    pub(crate) knee_sides: &'a [f32],
    /// Each foot's floor: the toe end's planted height it is never placed below (pose
    /// units; [`super::PoseTable`]'s `toe_floors`; none: no floor).
    pub(crate) toe_floors: &'a [f32],
}

/// Locks the feet of `legs` in `pose` (world coordinates of the database's skeleton, feet
/// planted by `contacts[foot]`) and puts them on the ground, `step` after the last call for
/// this character. Returns the character's height (world y: the pose's floor sits there) and
/// whether the ground answered badly for the first time for this character (the caller says
/// so, once).
#[allow(
    clippy::too_many_arguments,
    reason = "the legs, the pose and its contacts, the state, settings, ground, frame and step"
)]
pub(crate) fn place_feet(
    sk: &Skeleton,
    legs_of: Legs,
    pose: &mut Pose,
    contacts: &[bool],
    state: &mut FeetState,
    config: &FootLock,
    ground: &GroundInput,
    frame: PoseFrame,
    step: &FeetStep,
) -> (f32, bool) {
    let FeetStep {
        dt,
        blend,
        swing,
        rise,
        body: body_decay,
        ..
    } = *step;
    let bad = std::cell::Cell::new(false);
    let query = |p: Vec3, good: &mut Option<GroundPoint>| {
        let (x, z) = frame.ground_point(p);
        match ground
            .surface
            .ground_at(x, z)
            .and_then(GroundPoint::checked)
        {
            Some(g) => {
                *good = Some(g);
                g
            }
            None => {
                bad.set(true);
                good.unwrap_or(GroundPoint::flat(ground.fallback))
            }
        }
    };
    // Where only the height is wanted (under the root, under a foot's other points): no
    // normal; a bad answer is the last good one's height, else the fallback.
    let good_height = |p: Vec3| {
        let (x, z) = frame.ground_point(p);
        let h = ground.surface.height_at(x, z).filter(|h| h.is_finite());
        bad.set(bad.get() || h.is_none());
        h
    };
    let height = |p: Vec3, good: &Option<GroundPoint>| {
        good_height(p).unwrap_or_else(|| good.map_or(ground.fallback, |g| g.height))
    };
    let k = frame.scale;
    if let Some(h) = good_height(pose.root_translation) {
        state.root_ground = Some(h);
    }
    let under_root = state.root_ground.unwrap_or(ground.fallback);
    let body = match state.body {
        Some(b) if ground.smooth_body => under_root + (b - under_root) * body_decay,
        _ => under_root,
    };
    state.body = Some(body);
    let Legs {
        feet,
        knee_sides,
        toe_floors,
    } = legs_of;
    let n = feet.len().min(contacts.len());

    // Each foot's sole tilted to the ground, and its target for its toe end (pose coordinates).
    let mut targets = [Vec3::ZERO; MAX_FEET];
    // Each leg's hip (world position and rotation) and its joints with the sole tilted.
    let mut legs = [(Vec3::ZERO, Quat::IDENTITY, None); MAX_FEET];
    let n = n.min(targets.len());
    for k_foot in 0..n {
        let f = &feet[k_foot];
        let st = &mut state.feet[k_foot];
        let (hip, m_hip) = hip_frame(sk, pose, f.femur);
        let anim = chain(sk, f, pose, hip, m_hip);
        // The foot's floor (none: no floor). A toe the motion has below it is planted, whatever
        // the source's contact says: after an inertialized jump into a stance the old leg's
        // reach carries a swinging toe through the floor and along under it (CMU 16 under a
        // stick: toe ends 5.5 cm down, the capture's lowest 1.9 cm). Lifted to the floor
        // and left swinging, it skimmed along the ground instead (below); planted, it is
        // held, and steps after the motion if the motion goes on without it.
        let floor = toe_floors.get(k_foot).copied().unwrap_or(f32::NEG_INFINITY);
        let contact = config.enabled && (contacts[k_foot] || anim.toe.y < floor);
        // A held foot the motion's toe has left beyond STEP_DISTANCE (a jump between two
        // stances) steps after it instead of sliding there: it is released, and lands again
        // once it has arrived.
        if contact && st.planted && st.step_from.is_none() {
            let d = (st.lock - anim.toe).with_y(0.0).length();
            if d > STEP_DISTANCE {
                st.step_from = Some(d);
            }
        }
        let planted = contact && st.step_from.is_none();
        // The frame the foot lands: held where it is shown (where the motion has it, but for an
        // offset still fading: a contact back a frame after it dropped, a step not quite
        // arrived), facing as the motion's faces. Held where the motion has it instead, the
        // foot slid there along the ground as the offset faded.
        let lands = planted && !st.planted;
        if lands {
            st.lock = st
                .last
                .map_or(anim.toe, |shown| Vec3::new(shown.x, anim.toe.y, shown.z));
            st.lock_heading = None;
            st.turn = Quat::IDENTITY;
        }
        // Where the toe stands: held where it landed, or where the motion has it.
        let at = if planted { st.lock } else { anim.toe };
        let w = if planted { 1.0 } else { 0.0 };
        st.weight = w + (st.weight - w) * blend;
        // The tilt follows the lock's weight, rescaled to reach none at TILT_FADE (a tilt at
        // most 5 % of the full one apart from the weight's own): a swinging foot, its weight
        // halving every blend half-life, is level after four of them and skips the work.
        let weight = ((st.weight - TILT_FADE) / (1.0 - TILT_FADE)).max(0.0);
        // Where the ground's normal is not needed (a held toe's tilt was found where it landed;
        // a swinging foot past TILT_FADE is level), its height alone is asked.
        let here = if (planted && !lands) || (!planted && weight == 0.0) {
            GroundPoint::flat(height(at, &st.good))
        } else {
            query(at, &mut st.good)
        };
        // Level ground (the usual case) tilts nothing and costs nothing.
        let tilt_to = |normal: Vec3| {
            if normal.y > 1.0 - 1e-6 {
                Quat::IDENTITY
            } else {
                limited_tilt(normal, step.max_tilt)
            }
        };
        if lands {
            st.lock_tilt = tilt_to(here.normal);
        }
        let full = if planted {
            st.lock_tilt
        } else {
            tilt_to(here.normal)
        };
        let level = full == Quat::IDENTITY || weight == 0.0;
        let tilt = if level {
            Quat::IDENTITY
        } else {
            // Tilts are small: a normalised lerp is a slerp here, without its trigonometry.
            Quat::IDENTITY.lerp(full, weight)
        };
        // The heel is held with the toe: a planted foot keeps the heading it landed with (its
        // toe-to-ankle line about the vertical), so the blends do not swing the ankle about the
        // held toe; dragged after the motion's beyond MAX_FOOT_TURN; eased out on release.
        // Headings are unit directions and turns their cosines and sines, not angles: this runs
        // for every planted foot every frame, where an atan2, a wrap and a sine and cosine cost
        // more than the vector arithmetic.
        let back = (anim.ankle - anim.toe).with_y(0.0);
        let heel = back.length_squared();
        if planted && heel > MIN_HEEL * MIN_HEEL {
            let heading = Vec2::new(back.x, back.z) / heel.sqrt();
            let held = st.lock_heading.unwrap_or(heading);
            // The turn about +Y taking the motion's heading to the held one.
            let (mut c, mut s) = (heading.dot(held), heading.y * held.x - heading.x * held.y);
            if c < MAX_FOOT_TURN.0 {
                (c, s) = (MAX_FOOT_TURN.0, MAX_FOOT_TURN.1.copysign(s));
            }
            st.lock_heading = Some(
                Vec2::new(heading.x * c + heading.y * s, heading.y * c - heading.x * s)
                    .normalize_or(heading),
            );
            let (cos_half, sin_half) = half_turn(c, s);
            st.turn = Quat::from_xyzw(0.0, sin_half, 0.0, cos_half);
        }
        // Eased in and out with the lock; a normalised lerp is a slerp for turns this small.
        let turn = Quat::IDENTITY.lerp(st.turn, st.weight);
        let turned = turn.y.abs() > 5e-6;
        let tilt = if turned { tilt * turn } else { tilt };
        let tilted = if !level || turned {
            pose.rotations[f.foot + 1] = anim.m_tibia.conjugate() * tilt * anim.m_foot;
            refoot(sk, f, pose, &anim)
        } else {
            anim
        };
        // The foot's support: the ground height at which no point of the (tilted) foot is
        // nearer the ground under it than the motion has it above its floor; on a step's edge,
        // the higher step.
        let mut support = here.height;
        // The ankle and the ball from the toe end (pose units), and the lowest the toe end
        // may be at `at` with neither under the ground.
        let mut rels = [Vec3::ZERO; 2];
        let mut clear_at = here.height;
        for (rel_out, (a, t)) in rels
            .iter_mut()
            .zip([(anim.ankle, tilted.ankle), (anim.ball, tilted.ball)])
        {
            let rel = t - tilted.toe;
            *rel_out = rel;
            let g = height(Vec3::new(at.x + rel.x, 0.0, at.z + rel.z), &st.good);
            support = support.max(g + (a.y - rel.y - anim.toe.y) * k);
            clear_at = clear_at.max(g - rel.y * k);
        }
        // A swinging foot looks ahead along its path, so it rises before a step's edge
        // rather than after it.
        if let (false, Some(prev), true) = (planted, st.previous_toe, dt > 0.0) {
            let v = ((anim.toe - prev).with_y(0.0) * (LOOK_AHEAD / dt))
                .clamp_length_max(MAX_LOOK_AHEAD);
            support = support.max(height(anim.toe + v, &st.good));
        }
        st.previous_toe = Some(anim.toe);
        let support = if planted {
            // Through a stance the support only rises: a foot rolling over a step's edge
            // keeps standing on the higher step, not flickering between the two.
            match (st.planted, st.swing) {
                (true, Some(s)) => support.max(s),
                _ => support,
            }
        } else {
            st.swing
                .map_or(support, |s| support + (s - support) * swing)
        };
        st.swing = Some(support);
        // Never below the floor: the offline cleanup lifts toes the same way
        // (`super::toe_floor`). Only lifted, with the contact left to the source, the toes
        // of stick characters that stop skimmed the ground at 207 mm/s by issue 28's measure
        // (tests/runtime_feet.rs; 46 mm/s planted as above, released feet stepping back).
        let toe_y = anim.toe.y.max(floor);
        let raw = Vec3::new(at.x, support + toe_y * k, at.z);
        if planted != st.planted {
            // The target stays where it was shown: what of an earlier offset is still fading
            // is in `last` already.
            if let Some(last) = st.last {
                st.offset = last - raw;
            }
            // (A held foot that begins to step is released too: its step is its arc.)
            let away = st.offset.with_y(0.0).length();
            let steps_back = !planted && st.step_from.is_none() && away > RELEASE_STEP;
            st.release_from = steps_back.then_some(away);
            st.planted = planted;
            st.released = 0.0;
            st.lift_from = anim.toe.y;
        }
        // A released foot stays where it was held until the motion lifts it (a toe dragged
        // off the ground would otherwise slide back to the motion's toe along the ground), or
        // for RELEASE_WAIT at most; then its offset fades.
        let lift = if planted || st.step_from.is_some() {
            1.0
        } else {
            st.released += dt;
            let rise = ((anim.toe.y - st.lift_from) * k / RELEASE_RISE).clamp(0.0, 1.0);
            if st.released >= RELEASE_WAIT {
                1.0
            } else {
                rise
            }
        };
        let fade = 1.0 - lift * (1.0 - blend);
        let unfaded = st.offset;
        st.offset.x *= fade;
        st.offset.z *= fade;
        st.offset.y *= blend;
        if st.offset.length_squared() < 1e-12 {
            st.offset = Vec3::ZERO;
        }
        // A foot is never eased in below the ground: what would sink is shown at once.
        st.offset.y = st.offset.y.max(-MAX_SINK);
        // A stepping foot rises and falls over its way: half a sine of how far it has come,
        // its height a share of the way (a step, not a slide along the ground).
        let mut out = raw + st.offset;
        if let Some(from) = st.step_from {
            let left = st.offset.with_y(0.0).length();
            let arc = step_arc(from, left, k);
            out.y += arc;
            if left < STEP_ARRIVED {
                st.step_from = None;
            } else if !contact {
                // The motion lifts the foot mid-step: its height so far fades as an offset
                // does, and nothing waits for a toe already off the ground.
                st.offset.y += arc;
                st.released = RELEASE_WAIT;
                st.step_from = None;
            }
        }
        // A foot released away from the motion's toe (held while the motion went on: the
        // blends' drift through a stance, a toe held under the floor while the motion swung
        // on) steps back to it, over the ground rather than along it. Slid back, it read
        // 79 mm/s on stick characters that never stop (planted toe speed banded from the 1st
        // percentile), 41 stepping; random walkers' toes 4.7 → 1.5 mm/s, ankles 74.5 → 71.9.
        if let Some(from) = st.release_from {
            let left = st.offset.with_y(0.0).length();
            out.y += step_arc(from, left, k);
            if left < STEP_ARRIVED {
                st.release_from = None;
            }
        }
        // Off its hold, it goes over the ground on its way, not through it.
        if !planted {
            let ground = |p: Vec3| height(p, &st.good);
            let need = lowest_toe(out, st.offset, &rels, clear_at, k, ground);
            let cleared = clear_of_ground(out, raw + unfaded, st.last, dt, need);
            st.offset += cleared - out;
            out = cleared;
        }
        st.last = Some(out);
        targets[k_foot] = Vec3::new(out.x, (out.y - body) / k, out.z);
        legs[k_foot] = (hip, m_hip, Some(tilted));
    }
    let state_bad = bad.get();

    // Lower the pelvis as far as the leg that falls shortest needs.
    let mut needed: f32 = 0.0;
    let mut reaches = [None; MAX_FEET];
    for (k_foot, (f, &target)) in feet.iter().zip(&targets[..n]).enumerate() {
        let (hip, _, Some(ch)) = legs[k_foot] else {
            continue;
        };
        let goal = ch.ankle + (target - ch.toe) - hip;
        let leg = leg_reach(sk, f, &ch, hip);
        reaches[k_foot] = Some(leg);
        let reach = leg.reach;
        needed = needed.max(drop_needed(goal, reach));
    }
    let needed = needed.clamp(0.0, config.max_pelvis_drop.max(0.0) / k);
    // Lowered as fast as it may (the targets it follows move smoothly; a leg that asks for a
    // sudden drop is left short a few frames rather than the body jumping), raised slowly.
    state.drop = if needed >= state.drop {
        needed.min(state.drop + MAX_DROP_SPEED / k * dt)
    } else {
        needed + (state.drop - needed) * rise
    };
    // Risen back within a hundredth of a millimetre is risen back: the swinging feet on level
    // ground then skip their solve again.
    if state.drop < 1e-5 {
        state.drop = 0.0;
    }
    pose.root_translation.y -= state.drop;

    for (k_foot, (f, &target)) in feet.iter().zip(&targets[..n]).enumerate() {
        // A foot already where it should be (swinging on level ground) needs no solve.
        let ((hip, m_hip, Some(ch)), Some(leg)) = (legs[k_foot], reaches[k_foot]) else {
            continue;
        };
        let on_target = (ch.toe - target).length_squared() < MIN_CORRECTION * MIN_CORRECTION;
        if !target.is_finite() || (on_target && state.drop == 0.0) {
            continue;
        }
        let before = [f.femur, f.tibia, f.foot].map(|b| pose.rotations[b + 1]);
        // Lowering the root lowered the hips, and the legs with them.
        let down = Vec3::Y * state.drop;
        let ch = Chain {
            knee: ch.knee - down,
            ankle: ch.ankle - down,
            ball: ch.ball - down,
            toe: ch.toe - down,
            ..ch
        };
        let side = knee_sides.get(k_foot).copied();
        let hip = hip - down;
        // A source leg a hair straighter than the reach allows may stay so.
        let leg = leg.at_least((ch.ankle - hip).length());
        let wanted = target;
        let target = within_reach(target, &ch, hip, leg.reach);
        let good = state.feet[k_foot].good;
        let target = up_a_riser(target, wanted, |p| (height(p, &good) - body) / k);
        // A held foot its leg no longer reaches (the body gone on) steps after the motion's,
        // from where it is shown, next frame: it does not slide after the body.
        let st = &mut state.feet[k_foot];
        if st.planted && st.step_from.is_none() {
            let away = (target - ch.toe).with_y(0.0).length();
            if (wanted - target).with_y(0.0).length() > STEP_OUT_OF_REACH && away > STEP_ARRIVED {
                st.last = Some(Vec3::new(target.x, body + target.y * k, target.z));
                st.step_from = Some(away);
            }
        }
        solve_chain(sk, f, pose, (hip, m_hip), &ch, &leg, target, side);
        if [f.femur, f.tibia, f.foot]
            .iter()
            .any(|&b| !pose.rotations[b + 1].is_finite())
        {
            for (b, r) in [f.femur, f.tibia, f.foot].into_iter().zip(before) {
                pose.rotations[b + 1] = r;
            }
        }
    }
    let newly_bad = state_bad && !state.warned;
    state.warned |= state_bad;
    (body, newly_bad)
}

/// The balls (the foot bones' ends) and toe ends of `feet` in `pose` (pose coordinates), into
/// `out` (cleared first): where a character on its own rig puts its rig's toes
/// ([`crate::plugin`]'s rig legs).
pub(crate) fn toe_ends(sk: &Skeleton, feet: &[Foot], pose: &Pose, out: &mut Vec<[Vec3; 2]>) {
    out.clear();
    out.extend(feet.iter().map(|f| {
        let (hip, m_hip) = hip_frame(sk, pose, f.femur);
        let ch = chain(sk, f, pose, hip, m_hip);
        [ch.ball, ch.toe]
    }));
}

#[cfg(test)]
mod tests;
