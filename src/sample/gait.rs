//! The procedural gait of the sample clips: hip, knee, ankle, spine and arm curves over a gait
//! phase, with the root moved so the stance foot stays planted.

use super::skeleton::METRE;
use crate::formats::Amc;
use crate::formats::{AngleUnit, Asf, pose_from_channels};
use crate::skeleton::{JointTransforms, Pose, forward_kinematics};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{PI, TAU};

/// What a clip does over its length.
#[derive(Debug, Clone, Copy)]
pub(super) enum Script {
    /// Walk straight (with slight meandering).
    Walk,
    /// Jog straight.
    Jog,
    /// Walk while turning (degrees per second; positive turns left).
    Turn(f64),
    /// Walk, slow to a stop at `stop_at` seconds, then stand.
    WalkStop(f64),
    /// Jog, then slow to a walk at the given second.
    JogToWalk(f64),
    /// Walk, slow to a stop at the first second, stand, and set off again at the second: the
    /// way out of standing, without which a stop is a dead end the graph cannot keep. The
    /// stand is short (0.5 s): with 2 s of it, path following on the sample stopped and set
    /// off straight again at a corner, over and over, rather than turn.
    StopAndGo(f64, f64),
}

/// The clips of the sample: name, script, seconds.
pub(super) const CLIPS: &[(&str, Script, f64)] = &[
    ("walk_01", Script::Walk, 10.0),
    ("walk_02", Script::Walk, 8.0),
    ("jog_01", Script::Jog, 8.0),
    ("jog_02", Script::Jog, 6.0),
    ("turn_left_01", Script::Turn(45.0), 8.0),
    ("turn_right_01", Script::Turn(-45.0), 8.0),
    ("veer_left_01", Script::Turn(20.0), 6.0),
    ("walk_stop_01", Script::WalkStop(4.5), 7.0),
    ("jog_to_walk_01", Script::JogToWalk(4.0), 8.0),
];

/// The shipped sample's tenth clip, after [`CLIPS`]: a stop and a start. The generated
/// databases of any size (`generate-sample --minutes`) repeat [`CLIPS`] alone, so that those
/// measured at scale (`docs/measurements.md`) stay the motion they were.
pub(super) const STOP_AND_GO: (&str, Script, f64) =
    ("stop_and_go_01", Script::StopAndGo(3.5, 4.0), 7.5);

/// Smooth random variation: a sum of slow sines with random phases, in about [-1, 1].
struct Wobble {
    terms: [(f64, f64); 3],
}

impl Wobble {
    fn new(rng: &mut ChaCha8Rng) -> Self {
        let mut term = || (rng.random_range(0.05..0.35), rng.random_range(0.0..TAU));
        Self {
            terms: [term(), term(), term()],
        }
    }
    fn at(&self, t: f64) -> f64 {
        self.terms
            .iter()
            .map(|(f, p)| (TAU * f * t + p).sin())
            .sum::<f64>()
            / 2.0
    }
}

/// Gait parameters that vary between walking (`run = 0`) and jogging (`run = 1`).
struct Gait {
    freq: f64,
    hip_amp: f64,
    hip_mean: f64,
    knee_swing: f64,
    knee_stance: f64,
    arm_amp: f64,
    elbow: f64,
    lean: f64,
}

fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

fn gait(run: f64, move_amount: f64, personal: f64) -> Gait {
    let m = move_amount;
    Gait {
        freq: lerp(0.92, 1.38, run) * (1.0 + 0.04 * personal),
        hip_amp: lerp(21.0, 33.0, run) * m * (1.0 + 0.06 * personal),
        hip_mean: lerp(4.0, 12.0, run) * m,
        knee_swing: lerp(52.0, 95.0, run) * m,
        knee_stance: lerp(6.0, 18.0, run) * m + 3.0,
        arm_amp: lerp(16.0, 32.0, run) * m,
        elbow: lerp(14.0, 85.0, run) * m + 6.0,
        lean: lerp(3.0, 11.0, run) * m,
    }
}

/// Where each bone's channels start in a frame, by bone name.
struct ChannelOffsets {
    offsets: Vec<(String, usize)>,
    width: usize,
}

impl ChannelOffsets {
    fn new(s: &Asf) -> Self {
        let offsets = s
            .bones
            .iter()
            .zip(s.channel_offsets())
            .map(|(b, o)| (b.name.clone(), o))
            .collect();
        Self {
            offsets,
            width: s.channel_count(),
        }
    }
    fn at(&self, name: &str) -> usize {
        self.offsets
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, o)| *o)
            .unwrap_or_else(|| panic!("sample layout lacks bone {name}"))
    }
}

/// Generates one clip of the sample.
pub(super) fn generate_clip(
    skeleton: &Asf,
    name: &str,
    script: Script,
    seconds: f64,
    fps: f64,
    rng: &mut ChaCha8Rng,
) -> Amc {
    let layout = ChannelOffsets::new(skeleton);
    let frames = (seconds * fps).round() as usize;
    let dt = 1.0 / fps;
    let speed_wobble = Wobble::new(rng);
    let stride_wobble = Wobble::new(rng);
    let heading_wobble = Wobble::new(rng);
    let sway_wobble = Wobble::new(rng);
    let personal: f64 = rng.random_range(-1.0..1.0);
    let mut phase: f64 = rng.random_range(0.0..TAU);
    let mut yaw: f64 = rng.random_range(-180.0..180.0);
    let mut root_xz = [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)];

    let (lf, rf, lt, rt) = (
        skeleton.bone_index("lfoot").unwrap_or(0) + 1,
        skeleton.bone_index("rfoot").unwrap_or(0) + 1,
        skeleton.bone_index("ltoes").unwrap_or(0) + 1,
        skeleton.bone_index("rtoes").unwrap_or(0) + 1,
    );
    let (la, ra) = (
        skeleton.bone_index("ltibia").unwrap_or(0) + 1,
        skeleton.bone_index("rtibia").unwrap_or(0) + 1,
    );
    let mut clip = Amc::new(name, skeleton, fps, AngleUnit::Degrees);
    clip.comments
        .push(" synthetic sample clip made by bevy_motion_graph (not motion capture)".into());
    let mut ch = vec![0.0f64; layout.width];
    let mut pose = Pose::rest(skeleton);
    let mut fk = JointTransforms::with_joints(skeleton.joint_count());
    let mut prev_feet: Option<[[f64; 2]; 2]> = None;

    for f in 0..frames {
        let t = f as f64 * dt;
        let (run, moving, yaw_rate) = match script {
            Script::Walk => (0.0, 1.0, 6.0 * heading_wobble.at(t)),
            Script::Jog => (1.0, 1.0, 6.0 * heading_wobble.at(t)),
            Script::Turn(rate) => (0.0, 1.0, rate * (1.0 + 0.25 * heading_wobble.at(t))),
            Script::WalkStop(at) => {
                let m = ((at - t) / 1.6).clamp(0.0, 1.0);
                let m = m * m * (3.0 - 2.0 * m);
                (0.0, m, 5.0 * heading_wobble.at(t) * m)
            }
            Script::StopAndGo(stop, go) => {
                let m = ((stop - t) / 1.0).max((t - go) / 1.0).clamp(0.0, 1.0);
                let m = m * m * (3.0 - 2.0 * m);
                (0.0, m, 5.0 * heading_wobble.at(t) * m)
            }
            Script::JogToWalk(at) => {
                let r = ((at - t) / 2.0 + 0.5).clamp(0.0, 1.0);
                (r * r * (3.0 - 2.0 * r), 1.0, 6.0 * heading_wobble.at(t))
            }
        };
        let g = gait(run, moving * (1.0 + 0.05 * stride_wobble.at(t)), personal);
        // Slowing to a stand, the stride shrinks with `moving` but the swinging foot's lift
        // only with its square root, so the last short steps clear the floor rather than skim
        // it; standing (`moving` 0), the legs keep still, sway included, so both feet stay
        // planted. At full pace (`moving` 1) both factors are exactly 1.
        let lift = moving.powf(0.25);
        let knee_swing = if moving > 0.0 {
            g.knee_swing * lift / moving
        } else {
            0.0
        };
        phase += TAU * g.freq * (1.0 + 0.05 * speed_wobble.at(t)) * dt;
        yaw += yaw_rate * dt;
        ch.fill(0.0);
        let sway = sway_wobble.at(t);
        // Root: pitch forward with the lean; yaw is the heading. Translation is solved below.
        ch[3] = 0.3 * g.lean;
        ch[4] = yaw;
        let turn_lean = -0.08 * yaw_rate;
        for (side, offset) in [("l", 0.0), ("r", PI)] {
            let p = phase + offset;
            let mirror = if side == "l" { 1.0 } else { -1.0 };
            let swing = (p + 0.3).cos().max(0.0);
            let stance = (p + 0.3 + PI).cos().max(0.0);
            let femur = layout.at(&format!("{side}femur"));
            ch[femur] = -(g.hip_mean + g.hip_amp * p.sin()) - 25.0 * (lift - moving) * swing;
            ch[femur + 1] = mirror * 3.0 * moving * p.cos();
            ch[femur + 2] = mirror * (2.0 + 1.5 * sway * moving) + turn_lean;
            ch[layout.at(&format!("{side}tibia"))] =
                g.knee_stance * (1.0 + 0.3 * stance * moving) + knee_swing * swing.powf(2.0);
            let foot = layout.at(&format!("{side}foot"));
            ch[foot] = 6.0 * moving * p.sin() - 14.0 * lift * swing + 4.0;
            ch[foot + 1] = mirror * 2.0;
            ch[layout.at(&format!("{side}toes"))] = -8.0 * lift * swing.powf(3.0);
            // Arms swing against the leg on the same side.
            let humerus = layout.at(&format!("{side}humerus"));
            ch[humerus] = 0.0;
            ch[humerus + 1] = g.arm_amp * p.sin() - mirror * 4.0;
            ch[humerus + 2] = -mirror * (78.0 - 3.0 * sway);
            ch[layout.at(&format!("{side}radius"))] =
                -(g.elbow + 0.3 * g.arm_amp * (1.0 - p.sin()));
            let clav = layout.at(&format!("{side}clavicle"));
            ch[clav] = 2.0 * moving * p.sin();
            ch[clav + 1] = -mirror * 3.0;
            ch[layout.at(&format!("{side}wrist"))] = mirror * 10.0;
            ch[layout.at(&format!("{side}hand"))] = -10.0;
            ch[layout.at(&format!("{side}fingers"))] = 20.0 + 5.0 * sway;
            let thumb = layout.at(&format!("{side}thumb"));
            ch[thumb] = 10.0;
            ch[thumb + 1] = mirror * 15.0;
        }
        let lowerback = layout.at("lowerback");
        ch[lowerback] = g.lean + 1.5 * sway;
        ch[lowerback + 1] = 5.0 * moving * phase.sin();
        ch[lowerback + 2] = turn_lean;
        let thorax = layout.at("thorax");
        ch[thorax] = 0.5 * g.lean;
        ch[thorax + 1] = -7.0 * moving * phase.sin();
        let upperback = layout.at("upperback");
        ch[upperback + 1] = -2.0 * moving * phase.sin();
        let neck = layout.at("lowerneck");
        ch[neck] = -0.8 * g.lean;
        let head = layout.at("head");
        ch[head] = -4.0 + 2.0 * sway - 1.5 * moving * (2.0 * phase).sin();
        ch[head + 1] = 4.0 * sway;

        // Solve the root translation: FK with the root at the origin, then keep the stance
        // foot (the lower one) where it was and the lowest foot joint on the ground.
        pose_from_channels(skeleton, &ch, AngleUnit::Degrees, &mut pose);
        forward_kinematics(skeleton, &pose, &mut fk);
        let low = |a: usize, b: usize, c: usize| {
            fk.positions[a]
                .y
                .min(fk.positions[b].y)
                .min(fk.positions[c].y) as f64
        };
        let (left_low, right_low) = (low(la, lf, lt), low(ra, rf, rt));
        let xz = |j: usize| [fk.positions[j].x as f64, fk.positions[j].z as f64];
        let feet = [xz(lf), xz(rf)];
        let stance = if left_low <= right_low { 0 } else { 1 };
        if let Some(prev) = prev_feet {
            root_xz[0] += prev[stance][0] - feet[stance][0];
            root_xz[1] += prev[stance][1] - feet[stance][1];
        }
        prev_feet = Some(feet);
        ch[0] = root_xz[0] * METRE;
        ch[1] = -left_low.min(right_low) * METRE;
        ch[2] = root_xz[1] * METRE;
        for v in ch.iter_mut() {
            *v = (*v * 1e4).round() / 1e4;
        }
        clip.push_frame(&ch);
    }
    clip
}
