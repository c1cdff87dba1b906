//! Foot contact: when a toe counts as planted. One definition, used where contacts are found in
//! the source clips (the pose table, whose contacts the foot-skate cleanup locks) and where toe
//! sliding is measured (the evaluation), so a measured slide is the slide of the contacts the
//! cleanup works on.
//!
//! The rule is relative (height above the piece's own lowest toe position, speed in m/s), so it
//! depends neither on the capture's floor offset nor on its frame rate. It is the usual automatic
//! detection of foot plants ("low and slow") that the cleanup of Kovar, Schreiner & Gleicher 2002
//! ("Footskate cleanup for motion capture editing") starts from.

use glam::Vec3;

/// Toe height (m) above the piece's lowest toe position under which a foot can be planted.
pub(crate) const CONTACT_HEIGHT: f32 = 0.06;
/// Toe speed (m/s) under which a foot can be planted.
pub(crate) const CONTACT_SPEED: f32 = 1.2;
/// Shortest run of frames that counts as a plant (shorter ones are noise).
pub(crate) const MIN_CONTACT_FRAMES: usize = 4;

/// Which frames of one piece of motion have each foot planted, from its toe end positions
/// (`toes[frame * feet + foot]`, world metres, `fps` frames per second): the toe is less than
/// 6 cm above the lowest it gets in the piece and moves slower than
/// 1.2 m/s (central difference), for at least 4 frames in a row.
/// The result is laid out like `toes`.
pub fn detect_contacts(toes: &[Vec3], feet: usize, fps: f32) -> Vec<bool> {
    detect_contacts_sized(toes, feet, fps, 1.0)
}

/// [`detect_contacts`] on the toes of `skeleton`, its heights and speeds scaled to the
/// skeleton's size ([`crate::skeleton::body_size`]).
pub(crate) fn detect_contacts_of(
    skeleton: &crate::skeleton::Skeleton,
    toes: &[Vec3],
    feet: usize,
    fps: f32,
) -> Vec<bool> {
    detect_contacts_sized(toes, feet, fps, crate::skeleton::body_size(skeleton))
}

/// [`detect_contacts`] with its height and speed scaled by `size`.
fn detect_contacts_sized(toes: &[Vec3], feet: usize, fps: f32, size: f32) -> Vec<bool> {
    if feet == 0 {
        return Vec::new();
    }
    let frames = toes.len() / feet;
    let mut out = vec![false; toes.len()];
    for f in 0..feet {
        let ground = (0..frames)
            .map(|i| toes[i * feet + f].y)
            .fold(f32::INFINITY, f32::min);
        let at = |i: usize| toes[i * feet + f];
        for i in 0..frames {
            let (a, b) = (at(i.saturating_sub(1)), at((i + 1).min(frames - 1)));
            let span = ((i + 1).min(frames - 1) - i.saturating_sub(1)).max(1) as f32;
            let speed = (b - a).length() / span * fps;
            out[i * feet + f] =
                at(i).y - ground < CONTACT_HEIGHT * size && speed < CONTACT_SPEED * size;
        }
        // Drop runs too short to be a plant.
        for (s, e) in contact_runs(&out, frames, feet, f) {
            if e - s + 1 < MIN_CONTACT_FRAMES {
                (s..=e).for_each(|k| out[k * feet + f] = false);
            }
        }
    }
    out
}

/// The runs `(first, last)` of frames where `foot` is planted in `contacts`
/// (`contacts[frame * feet + foot]`, `frames` frames).
pub(crate) fn contact_runs(
    contacts: &[bool],
    frames: usize,
    feet: usize,
    foot: usize,
) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut t = 0;
    while t < frames {
        if !contacts[t * feet + foot] {
            t += 1;
            continue;
        }
        let s = t;
        while t < frames && contacts[t * feet + foot] {
            t += 1;
        }
        runs.push((s, t - 1));
    }
    runs
}

#[cfg(test)]
mod same_height {
    /// Travel from the feet (a stage below, which cannot import this one) plants toes as low as
    /// this rule does.
    #[test]
    fn travel_from_the_feet_plants_toes_at_the_contact_height() {
        assert_eq!(
            crate::formats::IN_PLACE_CONTACT_HEIGHT,
            super::CONTACT_HEIGHT
        );
    }
}
