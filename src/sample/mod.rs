//! A synthetic motion database the project makes itself: a CMU-topology skeleton and
//! procedurally animated clips (walking, jogging, turning left and right, stopping, and
//! stopping to stand and setting off again).
//!
//! This is not motion capture. The gait is a parametric model (hip, knee, ankle, spine and arm
//! curves over a gait phase) with slow random variation in speed, stride and heading, so that
//! different clips and different parts of one clip resemble each other without repeating: good
//! transitions exist between them, as in real data. The root's horizontal motion is not
//! scripted: each frame moves it so the lower (stance) foot stays where it was, and its height
//! puts the lowest foot joint on the ground, so the feet do not skate.
//!
//! `mograph generate-sample DIR` writes the files; the repository ships its output in
//! `assets/mocap/sample/`. `--minutes M [--fps F]` writes as much motion as asked for, the
//! clip scripts repeated with fresh variation (a test database of any size, without
//! downloading one).

mod gait;
mod skeleton;

pub(crate) use skeleton::sample_skeleton;

use crate::clip::Clip;
use crate::formats::Amc;
use crate::formats::Asf;
use crate::skeleton::Skeleton;
use gait::{CLIPS, STOP_AND_GO, generate_clip};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The seed the shipped sample was generated with.
pub const SAMPLE_SEED: u64 = 2002;

/// The whole sample database, generated from `seed` ([`SAMPLE_SEED`] for the shipped files).
pub fn generate_sample(seed: u64) -> (Asf, Vec<Amc>) {
    let skeleton = sample_skeleton();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let clips = CLIPS
        .iter()
        .chain(std::iter::once(&STOP_AND_GO))
        .map(|(name, script, seconds)| {
            generate_clip(
                &skeleton,
                &format!("sample_{name}"),
                *script,
                *seconds,
                crate::formats::DEFAULT_FPS,
                &mut rng,
            )
        })
        .collect();
    (skeleton, clips)
}

/// Writes the sample database into `dir` as `sample.asf` and `sample_*.amc`; returns the paths.
pub fn write_sample(dir: &std::path::Path, seed: u64) -> std::io::Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let (skeleton, clips) = generate_sample(seed);
    let mut written = Vec::new();
    let asf = dir.join("sample.asf");
    std::fs::write(&asf, crate::formats::write_asf(&skeleton))?;
    written.push(asf);
    for clip in &clips {
        let text = crate::formats::write_amc_with(clip, &skeleton, Some(4))
            .map_err(std::io::Error::other)?;
        let path = dir.join(format!("{}.amc", clip.name));
        std::fs::write(&path, text)?;
        written.push(path);
    }
    Ok(written)
}

/// At least `frames` frames of synthetic motion at `fps`, in memory: the sample's clip scripts
/// over and over, each with its own variation (what [`write_minutes`] writes, without files).
pub fn generate_frames(frames: usize, fps: f64, seed: u64) -> (Skeleton, Vec<Clip>) {
    let skeleton = sample_skeleton();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut clips = Vec::new();
    let mut total = 0;
    'rounds: for round in 1.. {
        for (name, script, length) in CLIPS {
            if total >= frames {
                break 'rounds;
            }
            let clip_name = format!("sample_{name}_{round:04}");
            let clip = generate_clip(&skeleton, &clip_name, *script, *length, fps, &mut rng);
            total += clip.frame_count();
            clips.push(clip.to_clip(&skeleton));
        }
    }
    (skeleton.skeleton().clone(), clips)
}

/// Writes `minutes` of synthetic motion at `fps` into `dir`: `sample.asf` and the sample's clip
/// scripts over and over (`sample_walk_01_0001.amc`, …), each with its own variation, clip by
/// clip so memory stays one clip's. Returns the files written and the frames in all.
pub fn write_minutes(
    dir: &std::path::Path,
    minutes: f64,
    fps: f64,
    seed: u64,
) -> std::io::Result<(Vec<std::path::PathBuf>, usize)> {
    std::fs::create_dir_all(dir)?;
    let skeleton = sample_skeleton();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let asf = dir.join("sample.asf");
    std::fs::write(&asf, crate::formats::write_asf(&skeleton))?;
    let mut written = vec![asf];
    let (mut seconds, mut frames) = (0.0, 0usize);
    'rounds: for round in 1.. {
        for (name, script, length) in CLIPS {
            if seconds >= minutes * 60.0 {
                break 'rounds;
            }
            let clip_name = format!("sample_{name}_{round:04}");
            let clip = generate_clip(&skeleton, &clip_name, *script, *length, fps, &mut rng);
            seconds += *length;
            frames += clip.frame_count();
            let text = crate::formats::write_amc_with(&clip, &skeleton, Some(4))
                .map_err(std::io::Error::other)?;
            let path = dir.join(format!("{clip_name}.amc"));
            std::fs::write(&path, text)?;
            written.push(path);
        }
    }
    Ok((written, frames))
}
