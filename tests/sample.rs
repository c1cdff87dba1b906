//! The shipped synthetic sample: it is what the generator makes, it is long enough, and it moves
//! like the clips say (walking and jogging speeds, turns, a stop, feet on the ground, no skating).

mod common;

use bevy_motion_graph::formats::{Amc, Asf, files_with_extension, read_amc, read_asf};
use bevy_motion_graph::sample::{SAMPLE_SEED, generate_sample};
use bevy_motion_graph::skeleton::{JointTransforms, forward_kinematics};
use glam::Vec3;

fn shipped() -> (Asf, Vec<Amc>) {
    let dir = common::sample_dir();
    let s = read_asf(dir.join("sample.asf")).unwrap();
    let clips = files_with_extension(&dir, "amc")
        .unwrap()
        .iter()
        .map(|p| read_amc(p, &s, 120.0).unwrap())
        .collect();
    (s, clips)
}

#[test]
fn shipped_files_are_the_generators_output() {
    let (s, clips) = shipped();
    let (gs, mut generated) = generate_sample(SAMPLE_SEED);
    assert_eq!(s, gs);
    generated.sort_by(|a, b| a.name.cmp(&b.name));
    assert_eq!(clips.len(), generated.len());
    for (a, b) in clips.iter().zip(&generated) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.frame_count(), b.frame_count());
        let worst = a
            .data()
            .iter()
            .zip(b.data())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst < 2e-4, "{}: differs by {worst}", a.name);
    }
}

struct Track {
    root: Vec<Vec3>,
    heading: Vec<f32>,
    feet: Vec<[Vec3; 2]>,
    head_y: Vec<f32>,
}

fn track(s: &Asf, c: &Amc) -> Track {
    let c = &c.to_clip(s);
    let j = |n: &str| s.bone_index(n).unwrap() + 1;
    let (lh, rh, lt, rt, head) = (
        j("lhipjoint"),
        j("rhipjoint"),
        j("ltoes"),
        j("rtoes"),
        j("head"),
    );
    let mut fk = JointTransforms::default();
    let mut t = Track {
        root: vec![],
        heading: vec![],
        feet: vec![],
        head_y: vec![],
    };
    for f in 0..c.frame_count() {
        forward_kinematics(s, &c.pose(f), &mut fk);
        let p = &fk.positions;
        let forward = (p[lh] - p[rh]).cross(Vec3::Y);
        t.root.push(p[0]);
        t.heading.push(forward.x.atan2(forward.z));
        t.feet.push([p[lt], p[rt]]);
        t.head_y.push(p[head].y);
    }
    t
}

fn speed(t: &Track, from: usize, to: usize) -> f32 {
    let d = t.root[to] - t.root[from];
    Vec3::new(d.x, 0.0, d.z).length() / ((to - from) as f32 / 120.0)
}

fn turned_degrees(t: &Track) -> f32 {
    let mut total = 0.0;
    for w in t.heading.windows(2) {
        let mut d = w[1] - w[0];
        if d > std::f32::consts::PI {
            d -= std::f32::consts::TAU;
        } else if d < -std::f32::consts::PI {
            d += std::f32::consts::TAU;
        }
        total += d;
    }
    total.to_degrees()
}

#[test]
fn the_sample_moves_as_its_clip_names_say() {
    let (s, clips) = shipped();
    let seconds: f64 = clips.iter().map(|c| c.duration_s()).sum();
    assert!(seconds >= 60.0, "{seconds} s");
    let get = |name: &str| {
        let c = clips.iter().find(|c| c.name == name).unwrap();
        track(&s, c)
    };
    let walk = get("sample_walk_01");
    let jog = get("sample_jog_01");
    let (walk_v, jog_v) = (speed(&walk, 0, 1199), speed(&jog, 0, 959));
    assert!((1.0..1.8).contains(&walk_v), "walking at {walk_v} m/s");
    assert!(
        jog_v > 1.3 * walk_v && jog_v < 4.5,
        "jogging at {jog_v} m/s"
    );
    let left = turned_degrees(&get("sample_turn_left_01"));
    let right = turned_degrees(&get("sample_turn_right_01"));
    assert!(left > 200.0, "turn left turned {left} degrees");
    assert!(right < -200.0, "turn right turned {right} degrees");
    eprintln!(
        "sample: walk {walk_v:.2} m/s, jog {jog_v:.2} m/s, turns {left:.0} and {right:.0} degrees"
    );
    let stop = get("sample_walk_stop_01");
    let n = stop.root.len();
    assert!(speed(&stop, 0, 360) > 0.8);
    assert!(
        speed(&stop, n - 121, n - 1) < 0.05,
        "still moving after the stop"
    );
    // Stopping to stand and setting off again: walking at both ends, standing still between
    // 3.5 s and 4 s with both feet where they stood (the way out of standing that the graph
    // needs to keep a stop).
    let go = get("sample_stop_and_go_01");
    let n = go.root.len();
    assert!(speed(&go, 0, 180) > 0.8, "not walking before the stop");
    assert!(
        speed(&go, n - 181, n - 1) > 0.8,
        "not walking after setting off"
    );
    let (still_from, still_to) = (3 * 120 + 60, 4 * 120);
    assert!(
        speed(&go, still_from, still_to) < 0.01,
        "moving while standing"
    );
    for foot in 0..2 {
        let drift = go.feet[still_from..=still_to]
            .iter()
            .map(|f| (f[foot] - go.feet[still_from][foot]).with_y(0.0).length())
            .fold(0.0, f32::max);
        assert!(drift < 1e-3, "a standing foot drifted {drift} m");
    }
    for c in &clips {
        let t = track(&s, c);
        for (f, feet) in t.feet.iter().enumerate() {
            let low = feet[0].y.min(feet[1].y);
            assert!(
                low > -0.01 && low < 0.08,
                "{} frame {f}: toes at {low} m",
                c.name
            );
            assert!(
                t.head_y[f] > 1.4,
                "{} frame {f}: head at {} m",
                c.name,
                t.head_y[f]
            );
        }
    }
}
