//! Changing a BVH motion's frame rate, so files captured at different rates can share one
//! database (graph windows and blends count frames, which must last equally long).
//!
//! Channels are interpolated linearly between the two nearest source frames, rotation channels
//! along the shorter way round (a step from 179° to −179° is 2°, not 358°). This is how Blender
//! resamples Euler F-curves; against a quaternion SLERP of the joint rotation it differs only
//! by the small coupling between axes within one source frame's step.

use super::Bvh;

/// `bvh` at `fps` frames per second, covering the same time span (from the first frame to
/// the last one the new rate reaches); returned as it is when already at that rate.
pub fn resample(bvh: Bvh, fps: f64) -> Bvh {
    let n = bvh.frame_count();
    let width = bvh.channel_count();
    let source_fps = bvh.fps();
    if n == 0 || (fps - source_fps).abs() <= 1e-9 * fps {
        return bvh;
    }
    let duration = (n - 1) as f64 / source_fps;
    let frames = (duration * fps + 1e-9).floor() as usize + 1;
    let rotation: Vec<bool> = bvh
        .joints
        .iter()
        .flat_map(|j| j.channels.iter().map(|c| c.axis().1))
        .collect();
    let mut data = Vec::with_capacity(frames * width);
    for i in 0..frames {
        let s = (i as f64 / fps * source_fps).min((n - 1) as f64);
        let a = s.floor() as usize;
        let b = (a + 1).min(n - 1);
        let w = s - a as f64;
        let (fa, fb) = (bvh.frame(a), bvh.frame(b));
        for c in 0..width {
            let mut d = fb[c] - fa[c];
            if rotation[c] {
                d -= 360.0 * (d / 360.0).round();
            }
            data.push(fa[c] + w * d);
        }
    }
    Bvh {
        joints: bvh.joints.clone(),
        frame_time: 1.0 / fps,
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::parse_bvh;

    const TWO: &str = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 4 Xposition Yposition Zposition Yrotation\n End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 3\nFrame Time: 0.5\n0 0 0 170\n1 0 0 -170\n3 0 0 -150\n";

    #[test]
    fn doubling_the_rate_interpolates_positions_and_angles_the_short_way() {
        let b = parse_bvh(TWO).unwrap();
        let r = resample(b.clone(), 4.0);
        assert_eq!(r.frame_count(), 5);
        assert_eq!(r.frame(1)[0], 0.5);
        assert_eq!(r.frame(1)[3], 180.0);
        assert_eq!(r.frame(3)[0], 2.0);
        assert!((r.frame(3)[3] + 160.0).abs() < 1e-12);
        assert_eq!(r.frame(4), b.frame(2));
        assert_eq!(resample(b.clone(), 2.0), b);
    }
}
