//! Headless load test: `--characters N --frames F` motion-graph characters on CMU subject 16
//! (or the bundled sample) on one thread, and the same hierarchies driven by bevy_animation's
//! `AnimationPlayer`; prints one JSON line.
//!
//! `cargo run --release --example stress --features animation-compare -- --characters 2000 --frames 300`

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
    let (folder, label) = stress::default_mocap();
    let mut app = stress::motion_graph_app(&folder, characters);
    let joints = app
        .world_mut()
        .query::<&bevy_motion_graph::plugin::Joint>()
        .iter(app.world())
        .count();
    let ours = stress::time_frames(&mut app, characters, frames);
    drop(app);
    let mut anim = stress::animation_player_app(&folder, characters);
    let theirs = stress::time_frames(&mut anim, characters, frames);
    println!(
        "{}",
        serde_json::json!({
            "characters": characters,
            "frames": frames,
            "data": label,
            "joints_per_character": joints / characters,
            "us_per_character_frame": (ours * 1000.0).round() / 1000.0,
            "ms_per_frame": (ours * characters as f64 / 1000.0 * 1000.0).round() / 1000.0,
            "animation_player_us_per_character_frame": (theirs * 1000.0).round() / 1000.0,
            "ratio_to_animation_player": (ours / theirs * 1000.0).round() / 1000.0,
            "threads": 1,
        })
    );
}
