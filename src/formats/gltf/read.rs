//! glTF 2.0 in: a file's skin as a [`Skeleton`] and each of its animations as a [`Clip`],
//! resampled to one rate, in the file's metres with Y up (glTF's own axes and units).
//!
//! The skeleton hangs from the hips (the deepest joint above two thighs, as a rig binding
//! finds them; the skin's top joint where no thighs are named): joints above the hips, and the
//! nodes above the skin, move the root but are not bones. Each node of the skin is turned into
//! bones as [`crate::skeleton::skeleton_of_nodes`] does (a node's bone ends at its first child),
//! so a pose's rotations are the nodes' world rotations relative to rest. Keys are sampled at
//! one rate for the whole file (the median key interval's, rounded to whole frames per second):
//! LINEAR translations and scales lerped, rotations slerped, STEP held, CUBICSPLINE evaluated as
//! the Hermite curve the spec defines; a joint without a channel holds its rest.
//!
//! Read with the `gltf` crate (both containers, every accessor layout); buffers are the GLB's
//! binary chunk, `data:` URIs or files beside the `.gltf`.

use crate::clip::Clip;
use crate::skeleton::{Pose, Skeleton, is_thigh, pose_of_nodes, skeleton_of_nodes};
use glam::{Affine3A, Quat, Vec3};
use gltf::animation::{Interpolation, util::ReadOutputs};
use std::path::Path;

/// Why a glTF file gave no motion: what is wrong, in one line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct GltfError(String);

/// What a glTF file's skin and animations are as motion: the skeleton, one clip per animation
/// (named by the animation), at `fps`.
#[derive(Debug, Clone)]
pub struct GltfMotion {
    /// The skin's joints from the hips down, as bones.
    pub skeleton: Skeleton,
    /// One clip per animation, in file order.
    pub clips: Vec<Clip>,
    /// The rate every clip was sampled at.
    pub fps: f64,
}

/// The fewest and the most frames per second a file is sampled at.
const FPS_RANGE: (f64, f64) = (1.0, 240.0);

/// Reads a `.glb` or `.gltf` file (external buffers beside it).
pub fn read_gltf(path: impl AsRef<Path>) -> Result<GltfMotion, GltfError> {
    let path = path.as_ref();
    let fail = |cause: String| GltfError(format!("{}: {cause}", path.display()));
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    parse_gltf(&bytes, path.parent()).map_err(|GltfError(cause)| fail(cause))
}

/// Parses glTF bytes (JSON or GLB); `dir` is where relative buffer URIs are read from.
pub fn parse_gltf(bytes: &[u8], dir: Option<&Path>) -> Result<GltfMotion, GltfError> {
    let err = |s: String| GltfError(s);
    let gltf = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| err(format!("not a glTF file: {e}")))?;
    let buffers = load_buffers(&gltf, dir)?;
    let doc = &gltf.document;
    let skin = match doc.skins().count() {
        0 => return Err(err("the file has no skin (no skeleton to move)".into())),
        _ => doc.skins().next().expect("counted"),
    };
    let nodes: Vec<gltf::Node> = doc.nodes().collect();
    let n_nodes = nodes.len();
    let mut parent = vec![None; n_nodes];
    for node in doc.nodes() {
        for c in node.children() {
            parent[c.index()] = Some(node.index());
        }
    }
    let names: Vec<String> = doc
        .nodes()
        .map(|n| {
            n.name()
                .map_or_else(|| format!("node_{}", n.index()), str::to_string)
        })
        .collect();
    let is_joint = {
        let mut j = vec![false; n_nodes];
        for node in skin.joints() {
            j[node.index()] = true;
        }
        j
    };
    let hips = hips_of(&parent, &names, &is_joint)
        .ok_or_else(|| err("the skin has no joints, or several roots".into()))?;
    // The skeleton's nodes: the hips and the joints below it, breadth first, children in the
    // file's order (a node's bone ends at its first child). A node met twice (a cycle, which
    // glTF forbids) is an error, not a loop.
    let mut seen = vec![false; n_nodes];
    seen[hips] = true;
    // A node's children, last first (a stack pops them in the file's order).
    let reversed = |k: usize| {
        let mut c: Vec<usize> = nodes[k].children().map(|c| c.index()).collect();
        c.reverse();
        c
    };
    let mut order = vec![hips];
    let mut node_parent = vec![None];
    let mut at = 0;
    while at < order.len() {
        let mut stack = reversed(order[at]);
        while let Some(c) = stack.pop() {
            if std::mem::replace(&mut seen[c], true) {
                return Err(err(format!("node `{}` is reached twice", names[c])));
            }
            if is_joint[c] {
                order.push(c);
                node_parent.push(Some(at));
            } else {
                // A node inside the skin that is no joint: its joints hang from the one above.
                stack.extend(reversed(c));
            }
        }
        at += 1;
    }
    let rest: Vec<Local> = doc
        .nodes()
        .map(|n| {
            let (t, r, s) = n.transform().decomposed();
            Local {
                t: Vec3::from_array(t),
                r: Quat::from_array(r).normalize(),
                s: Vec3::from_array(s),
            }
        })
        .collect();
    check_finite(&rest, &names)?;
    let tree = Tree::new(&parent);
    let rest_world = tree.world(&rest);
    let (positions, rotations) = node_frames(&rest_world, &order);
    let skeleton_names: Vec<String> = order.iter().map(|&k| names[k].clone()).collect();
    let (skeleton, joint) =
        skeleton_of_nodes(&skeleton_names, &node_parent, &positions).map_err(err)?;

    let animations: Vec<Animation> = doc
        .animations()
        .map(|a| read_animation(&a, &buffers))
        .collect::<Result<_, _>>()?;
    if animations.is_empty() {
        return Err(err("the file has no animations".into()));
    }
    let fps = rate_of(&animations);
    let mut clips = Vec::with_capacity(animations.len());
    let mut local = rest.clone();
    let mut pose = Pose::default();
    for a in &animations {
        let frames = ((a.end - a.start) * fps as f32 + 1e-3).floor() as usize + 1;
        let mut poses = Vec::with_capacity(frames);
        for f in 0..frames {
            let t = a.start + f as f32 / fps as f32;
            local.clone_from(&rest);
            for c in &a.channels {
                c.apply(t, &mut local[c.node]);
            }
            let world = tree.world(&local);
            let (p, r) = node_frames(&world, &order);
            pose_of_nodes(&skeleton, &joint, &rotations, &r, p[0], &mut pose);
            if !pose.root_translation.is_finite() || pose.rotations.iter().any(|q| !q.is_finite()) {
                return Err(err(format!(
                    "animation `{}` does not give a finite pose at {t:.3} s",
                    a.name
                )));
            }
            poses.push(pose.clone());
        }
        clips.push(Clip::from_poses(a.name.clone(), fps, &poses));
    }
    Ok(GltfMotion {
        skeleton,
        clips,
        fps,
    })
}

/// A node's transform.
#[derive(Debug, Clone, Copy)]
struct Local {
    t: Vec3,
    r: Quat,
    s: Vec3,
}

fn check_finite(rest: &[Local], names: &[String]) -> Result<(), GltfError> {
    match rest
        .iter()
        .position(|l| !(l.t.is_finite() && l.r.is_finite() && l.s.is_finite()))
    {
        Some(k) => Err(GltfError(format!(
            "node `{}` has a transform that is not finite",
            names[k]
        ))),
        None => Ok(()),
    }
}

/// The nodes in an order with every parent first, and their parents.
struct Tree {
    order: Vec<usize>,
    parent: Vec<Option<usize>>,
}

impl Tree {
    fn new(parent: &[Option<usize>]) -> Self {
        let n = parent.len();
        let mut children = vec![Vec::new(); n];
        let mut order: Vec<usize> = (0..n).filter(|&k| parent[k].is_none()).collect();
        for (k, p) in parent.iter().enumerate() {
            if let Some(p) = p {
                children[*p].push(k);
            }
        }
        let mut at = 0;
        while at < order.len() {
            let k = order[at];
            order.extend(children[k].iter().copied());
            at += 1;
        }
        Self {
            order,
            parent: parent.to_vec(),
        }
    }

    /// Every node's world transform (nodes on a cycle, which glTF forbids, stay at identity).
    fn world(&self, local: &[Local]) -> Vec<Affine3A> {
        let mut world = vec![Affine3A::IDENTITY; local.len()];
        for &k in &self.order {
            let l = local[k];
            let m = Affine3A::from_scale_rotation_translation(l.s, l.r, l.t);
            world[k] = match self.parent[k] {
                Some(p) => world[p] * m,
                None => m,
            };
        }
        world
    }
}

/// World positions and rotations of `order`'s nodes.
fn node_frames(world: &[Affine3A], order: &[usize]) -> (Vec<Vec3>, Vec<Quat>) {
    order
        .iter()
        .map(|&k| {
            let (_, r, t) = world[k].to_scale_rotation_translation();
            (t, r.normalize())
        })
        .unzip()
}

/// The hips: the deepest joint above two thighs, or else the one joint without a joint above it.
fn hips_of(parent: &[Option<usize>], names: &[String], is_joint: &[bool]) -> Option<usize> {
    // The nodes from `k` up (a cycle, which glTF forbids, ends the walk).
    let chain = |mut k: usize| {
        let mut up = vec![k];
        while let Some(p) = parent[k].filter(|_| up.len() <= parent.len()) {
            up.push(p);
            k = p;
        }
        up
    };
    let thighs: Vec<usize> = (0..parent.len())
        .filter(|&k| is_joint[k] && is_thigh(&names[k]))
        .collect();
    if let [a, b, ..] = thighs[..] {
        let (ca, cb) = (chain(a), chain(b));
        if let Some(&h) = ca.iter().skip(1).find(|k| cb.contains(k) && is_joint[**k]) {
            return Some(h);
        }
    }
    let mut tops = (0..parent.len())
        .filter(|&k| is_joint[k] && !chain(k).iter().skip(1).any(|&p| is_joint[p]));
    let top = tops.next()?;
    tops.next().is_none().then_some(top)
}

/// One animation's channels, read and checked.
struct Animation {
    name: String,
    start: f32,
    end: f32,
    channels: Vec<Channel>,
}

/// One channel: a node's translation, rotation or scale over time.
struct Channel {
    node: usize,
    times: Vec<f32>,
    /// Per key, four floats (xyz and 0, or a quaternion); for CUBICSPLINE, three per key
    /// (in-tangent, value, out-tangent).
    values: Vec<[f32; 4]>,
    property: Property,
    interpolation: Interpolation,
}

#[derive(Clone, Copy, PartialEq)]
enum Property {
    Translation,
    Rotation,
    Scale,
}

impl Channel {
    /// Sets `local`'s property to the channel's value at `t`.
    fn apply(&self, t: f32, local: &mut Local) {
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

fn read_animation(a: &gltf::Animation, buffers: &[Vec<u8>]) -> Result<Animation, GltfError> {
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
fn rate_of(animations: &[Animation]) -> f64 {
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

/// The file's buffers: the GLB binary chunk, `data:` URIs, or files under `dir`.
fn load_buffers(gltf: &gltf::Gltf, dir: Option<&Path>) -> Result<Vec<Vec<u8>>, GltfError> {
    use base64::Engine as _;
    let mut out = Vec::new();
    for b in gltf.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => gltf
                .blob
                .clone()
                .ok_or_else(|| GltfError("the GLB has no binary chunk for buffer 0".into()))?,
            gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let encoded = rest.split_once(";base64,").map(|(_, d)| d).ok_or_else(|| {
                        GltfError(format!(
                            "buffer {}: a data URI that is not base64",
                            b.index()
                        ))
                    })?;
                    base64::engine::general_purpose::STANDARD
                        .decode(encoded)
                        .map_err(|e| GltfError(format!("buffer {}: {e}", b.index())))?
                } else {
                    let path = dir.unwrap_or(Path::new(".")).join(uri);
                    std::fs::read(&path).map_err(|e| {
                        GltfError(format!("buffer {} ({}): {e}", b.index(), path.display()))
                    })?
                }
            }
        };
        if data.len() < b.length() {
            return Err(GltfError(format!(
                "buffer {} has {} bytes, the file says {}",
                b.index(),
                data.len(),
                b.length()
            )));
        }
        out.push(data);
    }
    Ok(out)
}
