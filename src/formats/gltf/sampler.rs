//! A glTF animation's channels as curves: each sampler's keys read and checked, and sampled at
//! any time as the spec's interpolation says (LINEAR lerped or, for rotations, slerped; STEP
//! held; CUBICSPLINE the Hermite curve of glTF 2.0's appendix C).

use super::error::GltfError;
use glam::{Quat, Vec3};
use gltf::animation::{Interpolation, util::ReadOutputs};

/// The fewest and the most frames per second a file is sampled at.
pub(super) const FPS_RANGE: (f64, f64) = (1.0, 240.0);

/// One animation's channels, read and checked.
pub(super) struct Animation {
    pub(super) name: String,
    pub(super) start: f32,
    pub(super) end: f32,
    pub(super) channels: Vec<Channel>,
}

/// One channel: a node's translation, rotation or scale over time.
pub(super) struct Channel {
    pub(super) node: usize,
    pub(super) times: Vec<f32>,
    /// Per key, four floats (xyz and 0, or a quaternion); for CUBICSPLINE, three per key
    /// (in-tangent, value, out-tangent).
    values: Vec<[f32; 4]>,
    property: Property,
    interpolation: Interpolation,
}

#[derive(Clone, Copy, PartialEq)]
pub(super) enum Property {
    Translation,
    Rotation,
    Scale,
}

impl Channel {
    /// Sets `local`'s property to the channel's value at `t`.
    pub(super) fn apply(&self, t: f32, local: &mut Local) {
        let v = self.sample(t);
        match self.property {
            Property::Translation => local.t = Vec3::new(v[0], v[1], v[2]),
            Property::Scale => local.s = Vec3::new(v[0], v[1], v[2]),
            Property::Rotation => local.r = Quat::from_array(v).normalize(),
        }
    }

    fn value(&self, k: usize) -> [f32; 4] {
        match self.interpolation {
            Interpolation::CubicSpline => self.values[3 * k + 1],
            _ => self.values[k],
        }
    }

    fn sample(&self, t: f32) -> [f32; 4] {
        let last = self.times.len() - 1;
        let next = self.times.partition_point(|&x| x <= t);
        if next == 0 {
            return self.value(0);
        }
        if next > last {
            return self.value(last);
        }
        let k = next - 1;
        let dt = self.times[next] - self.times[k];
        let u = ((t - self.times[k]) / dt).clamp(0.0, 1.0);
        let (a, b) = (self.value(k), self.value(next));
        match self.interpolation {
            Interpolation::Step => a,
            Interpolation::Linear if self.property == Property::Rotation => {
                Quat::from_array(a).slerp(Quat::from_array(b), u).to_array()
            }
            Interpolation::Linear => std::array::from_fn(|i| a[i] + (b[i] - a[i]) * u),
            Interpolation::CubicSpline => {
                let (out_a, in_b) = (self.values[3 * k + 2], self.values[3 * next]);
                let (u2, u3) = (u * u, u * u * u);
                let (h00, h10, h01, h11) = (
                    2.0 * u3 - 3.0 * u2 + 1.0,
                    u3 - 2.0 * u2 + u,
                    -2.0 * u3 + 3.0 * u2,
                    u3 - u2,
                );
                std::array::from_fn(|i| {
                    h00 * a[i] + h10 * dt * out_a[i] + h01 * b[i] + h11 * dt * in_b[i]
                })
            }
        }
    }
}

pub(super) fn read_animation(
    a: &gltf::Animation,
    buffers: &[Vec<u8>],
) -> Result<Animation, GltfError> {
    let name = a
        .name()
        .map_or_else(|| format!("animation_{}", a.index()), str::to_string);
    let fail = |what: String| GltfError(format!("animation `{name}`: {what}"));
    let mut channels = Vec::new();
    for c in a.channels() {
        let reader = c.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
        let node = c.target().node().index();
        let times: Vec<f32> = reader
            .read_inputs()
            .ok_or_else(|| fail("a sampler's key times cannot be read".into()))?
            .collect();
        if times.is_empty() || times.iter().any(|t| !t.is_finite()) {
            return Err(fail(
                "a sampler has no keys or key times that are not finite".into(),
            ));
        }
        if times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(fail(format!(
                "a sampler's key times do not increase (node {node})"
            )));
        }
        let (property, values): (Property, Vec<[f32; 4]>) = match reader.read_outputs() {
            Some(ReadOutputs::Translations(v)) => (
                Property::Translation,
                v.map(|[x, y, z]| [x, y, z, 0.0]).collect(),
            ),
            Some(ReadOutputs::Scales(v)) => {
                (Property::Scale, v.map(|[x, y, z]| [x, y, z, 0.0]).collect())
            }
            Some(ReadOutputs::Rotations(v)) => (Property::Rotation, v.into_f32().collect()),
            Some(ReadOutputs::MorphTargetWeights(_)) => continue,
            None => return Err(fail("a sampler's values cannot be read".into())),
        };
        let interpolation = c.sampler().interpolation();
        let per_key = if interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        if values.len() != times.len() * per_key {
            return Err(fail(format!(
                "a sampler has {} values for {} keys",
                values.len(),
                times.len()
            )));
        }
        if values.iter().flatten().any(|v| !v.is_finite()) {
            return Err(fail(format!(
                "a sampler has values that are not finite (node {node})"
            )));
        }
        channels.push(Channel {
            node,
            times,
            values,
            property,
            interpolation,
        });
    }
    if channels.is_empty() {
        return Err(fail("no channel moves a node".into()));
    }
    let start = channels
        .iter()
        .map(|c| c.times[0])
        .fold(f32::INFINITY, f32::min);
    let end = channels
        .iter()
        .map(|c| c.times[c.times.len() - 1])
        .fold(f32::NEG_INFINITY, f32::max);
    Ok(Animation {
        name,
        start,
        end,
        channels,
    })
}

/// One rate for every clip: the median interval between keys over every channel, as whole
/// frames per second.
pub(super) fn rate_of(animations: &[Animation]) -> f64 {
    let mut dts: Vec<f32> = animations
        .iter()
        .flat_map(|a| &a.channels)
        .flat_map(|c| c.times.windows(2).map(|w| w[1] - w[0]))
        .collect();
    if dts.is_empty() {
        return 30.0;
    }
    let mid = dts.len() / 2;
    let (_, dt, _) = dts.select_nth_unstable_by(mid, f32::total_cmp);
    (1.0 / f64::from(*dt))
        .round()
        .clamp(FPS_RANGE.0, FPS_RANGE.1)
}

/// A node's transform.
#[derive(Debug, Clone, Copy)]
pub(super) struct Local {
    pub(super) t: Vec3,
    pub(super) r: Quat,
    pub(super) s: Vec3,
}
