//! Headless load test: `--characters N --frames F` motion-graph characters on CMU subject 16
//! (or the bundled sample) on one thread, and the same hierarchies driven by bevy_animation's
//! `AnimationPlayer`; prints one JSON line.
//!
//! `cargo run --release --example stress --features animation-compare -- --characters 2000 --frames 300`
//! (`--no-compare` skips the AnimationPlayer run, for profiling; `--stick` also times the same
//! characters each steered by a random stick through `MovementInput`; `--retargeted` also times the
//! same characters each driving its own rig through `CharacterRig`; `--feet` also times the same
//! characters with foot locking off (`feet_off`) and on over a hilly `Ground` height field
//! (`feet_on_hills`); `--no-feet` turns locking off in the main run; `--breakdown` prints the time
//! of each phase to stderr; `--change-ticks` turns on
//! `TransformWrites::Propagate`; `--single-threaded` runs both apps' schedules with Bevy's
//! `SingleThreadedExecutor`; `--mocap DIR` names the capture folder, else CMU 16 from
//! `$MOCAP_DIR`, else the bundled sample, said on stderr).
//!
//! `--soak` checks instead of timing: every joint transform every frame (`non_finite`), the
//! transitions of every character in every simulated minute at 60 Hz (`stuck_minutes`), and
//! peak memory after the first minute and at the end (`peak_rss_mib_*`). The hour-long soak:
//! `cargo run --release --example stress --features animation-compare -- --soak --characters 100 --frames 216000`.

#[path = "common/soak.rs"]
mod soak;
#[path = "common/stress.rs"]
mod stress;

fn arg(name: &str, default: usize) -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|v| {
            v.parse().unwrap_or_else(|_| {
                eprintln!("{name}: expected a number, got {v}");
                std::process::exit(1)
            })
        })
        .unwrap_or(default)
}

fn main() {
    let characters = arg("--characters", 2000).max(1);
    let frames = arg("--frames", 300).max(1);
    let args: Vec<String> = std::env::args().collect();
    let (folder, label): (std::path::PathBuf, String) =
        match args.iter().position(|a| a == "--mocap") {
            Some(i) => {
                let Some(dir) = args.get(i + 1).map(std::path::PathBuf::from) else {
                    eprintln!("--mocap: name a folder");
                    std::process::exit(2)
                };
                if !dir.is_dir() {
                    eprintln!("{}: no such folder", dir.display());
                    std::process::exit(1)
                }
                let dir = std::fs::canonicalize(&dir).unwrap_or(dir);
                let label = stress::data_label(&dir);
                (dir, label)
            }
            None => {
                let (folder, label) = stress::default_mocap();
                if label == "sample" {
                    eprintln!("stress: no CMU 16 under $MOCAP_DIR; measuring the bundled sample");
                }
                (folder, label.to_string())
            }
        };
    let change_ticks = std::env::args().any(|a| a == "--change-ticks");
    let no_feet = std::env::args().any(|a| a == "--no-feet");
    let mut app = stress::motion_graph_app_with(
        &folder,
        characters,
        bevy_motion_graph::plugin::MotionGraphPlugin {
            transform_writes: if change_ticks {
                bevy_motion_graph::plugin::TransformWrites::Propagate
            } else {
                bevy_motion_graph::plugin::TransformWrites::Direct
            },
            feet: if no_feet {
                stress::feet_off()
            } else {
                Default::default()
            },
            ..Default::default()
        },
    );
    let breakdown = std::env::args().any(|a| a == "--breakdown");
    let inline = std::env::args().any(|a| a == "--single-threaded");
    if inline {
        stress::single_threaded(&mut app);
    }
    if breakdown {
        stress::add_breakdown(&mut app);
        app.update();
        app.insert_resource(stress::Breakdown::default());
    }
    let joints = app
        .world_mut()
        .query::<&bevy_motion_graph::plugin::Joint>()
        .iter(app.world())
        .count();
    if std::env::args().any(|a| a == "--soak") {
        let passed = run_soak(&mut app, characters, frames, &label, &folder, joints);
        if !passed {
            std::process::exit(1);
        }
        return;
    }
    let ours = stress::time_frames(&mut app, characters, frames);
    if breakdown {
        let b = *app.world().resource::<stress::Breakdown>();
        let per = |s: f64| (s * 1e6 / (characters * frames) as f64 * 1000.0).round() / 1000.0;
        let phases: serde_json::Map<String, serde_json::Value> = stress::PHASES
            .iter()
            .zip(b.phases)
            .map(|(n, s)| (n.to_string(), per(s).into()))
            .collect();
        eprintln!(
            "{}",
            serde_json::json!({ "us_per_character_frame_by_phase": phases })
        );
    }
    drop(app);
    let mut out = serde_json::json!({
        "characters": characters,
        "frames": frames,
        "data": &label,
        "joints_per_character": joints / characters,
        "us_per_character_frame": (ours * 1000.0).round() / 1000.0,
        "ms_per_frame": (ours * characters as f64 / 1000.0 * 1000.0).round() / 1000.0,
        "change_ticks": change_ticks,
        "foot_lock": !no_feet,
        "executor": if inline { "single-threaded" } else { "multi-threaded" },
        "threads": 1,
    });
    if std::env::args().any(|a| a == "--retargeted") {
        // The same characters, each driving its own rig (the database skeleton spawned as a
        // glTF-shaped hierarchy) through the retargeting path.
        let mut rigged = stress::retargeted_app(
            &folder,
            characters,
            bevy_motion_graph::plugin::MotionGraphPlugin::default(),
        );
        if inline {
            stress::single_threaded(&mut rigged);
        }
        if breakdown {
            stress::add_breakdown(&mut rigged);
            rigged.update();
            rigged.insert_resource(stress::Breakdown::default());
        }
        let theirs = stress::time_frames(&mut rigged, characters, frames);
        if breakdown {
            print_phases("retargeted", &rigged, characters * frames);
        }
        out["retargeted_us_per_character_frame"] = ((theirs * 1000.0).round() / 1000.0).into();
        out["retargeted_ratio"] = ((theirs / ours * 1000.0).round() / 1000.0).into();
    }
    if std::env::args().any(|a| a == "--feet") {
        // The same characters with their feet left as the motion has them (no lock, flat
        // ground: a plain character), locked on flat ground, and locked on a hilly height field.
        let mut plain = stress::motion_graph_app_with(
            &folder,
            characters,
            bevy_motion_graph::plugin::MotionGraphPlugin {
                feet: stress::feet_off(),
                ..Default::default()
            },
        );
        let mut hills = stress::motion_graph_app(&folder, characters);
        hills.insert_resource(stress::hills());
        let mut app2 = stress::motion_graph_app(&folder, characters);
        for app in [&mut plain, &mut hills, &mut app2] {
            if inline {
                stress::single_threaded(app);
            }
        }
        // This machine's speed drifts from second to second: the three apps take turns, ten
        // rounds of a tenth of the frames each, and each ratio is the median of its rounds'.
        let rounds = 10;
        let slice = (frames / rounds).max(1);
        let (mut plain_us, mut hills_us, mut flat_us) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..rounds {
            plain_us.push(stress::time_frames(&mut plain, characters, slice));
            flat_us.push(stress::time_frames(&mut app2, characters, slice));
            hills_us.push(stress::time_frames(&mut hills, characters, slice));
        }
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let ratio = |a: &[f64], b: &[f64]| median(a.iter().zip(b).map(|(x, y)| x / y).collect());
        let r = |v: f64| (v * 1000.0).round() / 1000.0;
        out["feet_off_us_per_character_frame"] = r(median(plain_us.clone())).into();
        out["feet_on_flat_us_per_character_frame"] = r(median(flat_us.clone())).into();
        out["feet_on_hills_us_per_character_frame"] = r(median(hills_us.clone())).into();
        out["feet_on_flat_ratio_to_feet_off"] = r(ratio(&flat_us, &plain_us)).into();
        out["feet_on_hills_ratio_to_feet_off"] = r(ratio(&hills_us, &plain_us)).into();
    }
    if std::env::args().any(|a| a == "--stick") {
        // The same characters, each steered by its own random stick (`MovementInput`: motion
        // matching every 0.1 s), against the random walk above.
        let mut steered = stress::motion_graph_app(&folder, characters);
        stress::add_sticks(&mut steered);
        if inline {
            stress::single_threaded(&mut steered);
        }
        for _ in 0..60 {
            steered.update();
        }
        if breakdown {
            stress::add_breakdown(&mut steered);
            steered.update();
            steered.insert_resource(stress::Breakdown::default());
        }
        let theirs = stress::time_frames(&mut steered, characters, frames);
        if breakdown {
            print_phases("stick", &steered, characters * frames);
        }
        out["stick_us_per_character_frame"] = ((theirs * 1000.0).round() / 1000.0).into();
        out["stick_ratio_to_random_walk"] = ((theirs / ours * 1000.0).round() / 1000.0).into();
    }
    if !std::env::args().any(|a| a == "--no-compare") {
        let mut anim = stress::animation_player_app(&folder, characters);
        if inline {
            stress::single_threaded(&mut anim);
        }
        let theirs = stress::time_frames(&mut anim, characters, frames);
        out["animation_player_us_per_character_frame"] =
            ((theirs * 1000.0).round() / 1000.0).into();
        out["ratio_to_animation_player"] = ((ours / theirs * 1000.0).round() / 1000.0).into();
    }
    println!("{out}");
}

/// `--soak`: `frames` frames with every joint checked and transitions counted per minute;
/// prints its findings and returns whether they pass [`soak::Findings::failures`] (the process
/// then exits non-zero, so the soak is a gate).
fn run_soak(
    app: &mut bevy::prelude::App,
    characters: usize,
    frames: usize,
    label: &str,
    folder: &std::path::Path,
    joints: usize,
) -> bool {
    use bevy::prelude::*;
    app.init_resource::<soak::Soak>();
    app.add_systems(
        PostUpdate,
        soak::check.after(bevy::transform::TransformSystems::Propagate),
    );
    let chars: Vec<Entity> = app
        .world_mut()
        .query_filtered::<Entity, With<bevy_motion_graph::plugin::MotionCharacter>>()
        .iter(app.world())
        .collect();
    let t = std::time::Instant::now();
    let mut after_minute = None;
    for f in 1..=frames {
        app.update();
        if f % soak::MINUTE == 0 {
            soak::end_minute(&mut app.world_mut().resource_mut::<soak::Soak>(), &chars);
            if f == soak::MINUTE {
                after_minute = soak::peak_rss_mib();
            }
        }
    }
    let s = app.world().resource::<soak::Soak>();
    let end = soak::peak_rss_mib();
    let round = |v: f64| (v * 10.0).round() / 10.0;
    let mut out = serde_json::json!({
        "soak": true,
        "characters": characters,
        "frames": frames,
        "simulated_minutes": s.minutes,
        "data": label,
        "folder": folder.display().to_string(),
        "joints_per_character": joints / characters.max(1),
        "non_finite": s.non_finite,
        "stuck_minutes": s.stuck_minutes,
        "transitions": s.transitions,
        "seconds": round(t.elapsed().as_secs_f64()),
    });
    // Left out, not null, where the kernel does not say.
    if let Some(m) = after_minute {
        out["peak_rss_mib_after_one_minute"] = round(m).into();
    }
    if let Some(m) = end {
        out["peak_rss_mib"] = round(m).into();
    }
    let failures = soak::failures(s, after_minute, end);
    out["passed"] = failures.is_empty().into();
    println!("{out}");
    for f in &failures {
        eprintln!("soak failed: {f}");
    }
    failures.is_empty()
}

/// Prints the time per character-frame of each phase of `app`'s frames (`--breakdown`).
fn print_phases(label: &str, app: &bevy::prelude::App, character_frames: usize) {
    let b = *app.world().resource::<stress::Breakdown>();
    let per = |s: f64| (s * 1e6 / character_frames as f64 * 1000.0).round() / 1000.0;
    let phases: Vec<String> = stress::PHASES
        .iter()
        .zip(b.phases)
        .map(|(n, s)| format!("{n} {}", per(s)))
        .collect();
    eprintln!(
        "{label}, us per character frame by phase: {}",
        phases.join(", ")
    );
}
