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

use super::error::GltfError;
use super::joints::{deforming_nodes, kept_joints};
use super::sampler::{Animation, FPS_RANGE, Local, rate_of, read_animation};
use crate::clip::Clip;
use crate::formats::{IN_PLACE_SPEED, root_ground_speed, travel_from_feet};
use crate::skeleton::{Pose, Skeleton, is_thigh, pose_of_nodes, skeleton_of_nodes};
use glam::{Affine3A, Quat, Vec3};
use std::path::Path;

/// What a glTF file's skin and animations are as motion: the skeleton, one clip per animation
/// (named by the animation), at `fps`.
#[derive(Debug, Clone)]
pub struct GltfMotion {
    /// The skin's joints that carry the body, from the hips down, as bones.
    pub skeleton: Skeleton,
    /// One clip per animation, in file order.
    pub clips: Vec<Clip>,
    /// The rate every clip was sampled at.
    pub fps: f64,
    /// The skin's joints left out of the skeleton: those above the root joint, and the rig's
    /// helpers ([`GltfOptions::keep_all_joints`] keeps them).
    pub dropped_joints: Vec<String>,
    /// For each clip, whether the file has it in place and its root travel came from its feet.
    pub from_feet: Vec<bool>,
    /// What the file holds that the motion does not need and was not read, one line each (a
    /// required extension for meshes, mesh weights that could not be read).
    pub skipped: Vec<String>,
}

/// How a glTF file is read as motion. The default reads the first skin, roots the skeleton at
/// the hips and keeps the joints that carry the body.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct GltfOptions {
    /// The skin to read, by name, where a file has several (default: the first, when every
    /// skin has the same joints).
    pub skin: Option<String>,
    /// The joint whose motion is the root's (default: the hips, the deepest joint above the
    /// two thighs).
    pub root_joint: Option<String>,
    /// Keep every joint of the skin below the root, a control rig's helpers included.
    pub keep_all_joints: bool,
    /// Sample every clip at this rate (default: the file's own, its median key interval).
    pub fps: Option<f64>,
    /// Leave clips made in place as they are (by default a clip whose root does not travel
    /// gets the travel its planted feet imply, [`crate::formats::travel_from_feet`]).
    pub keep_in_place: bool,
}

/// The longest animation read (seconds): keys far apart in time would otherwise ask for
/// frames without bound (an hour at 240 fps is under a million).
const MAX_SECONDS: f32 = 3600.0;

/// Reads a `.glb` or `.gltf` file (external buffers beside it).
pub fn read_gltf(path: impl AsRef<Path>, options: &GltfOptions) -> Result<GltfMotion, GltfError> {
    let path = path.as_ref();
    let fail = |cause: String| GltfError(format!("{}: {cause}", path.display()));
    let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    parse_gltf(&bytes, path.parent(), options).map_err(|GltfError(cause)| fail(cause))
}

/// What a required extension concerns, for the line that says it was not read.
fn extension_reach(name: &str) -> &'static str {
    const MESH: [&str; 3] = [
        "KHR_draco_mesh_compression",
        "KHR_mesh_quantization",
        "EXT_mesh_gpu_instancing",
    ];
    if MESH.contains(&name) {
        "mesh data: the motion does not need it"
    } else if name.starts_with("KHR_materials") || name.contains("texture") {
        "materials: the motion does not need them"
    } else {
        "not read: a motion it changes is read without it"
    }
}

/// The skin `options` names, or the file's first when all its skins have the same joints.
fn chosen_skin<'a>(
    doc: &'a gltf::Document,
    options: &GltfOptions,
) -> Result<gltf::Skin<'a>, GltfError> {
    let err = |s: String| GltfError(s);
    let name = |s: &gltf::Skin| {
        s.name()
            .map_or_else(|| format!("skin {}", s.index()), str::to_string)
    };
    if let Some(wanted) = &options.skin {
        return doc
            .skins()
            .find(|s| s.name() == Some(wanted.as_str()))
            .ok_or_else(|| err(format!("no skin is named `{wanted}`")));
    }
    let mut skins = doc.skins();
    let first = skins
        .next()
        .ok_or_else(|| err("the file has no skin (no skeleton to move)".into()))?;
    let joints = |s: &gltf::Skin| {
        let mut j: Vec<usize> = s.joints().map(|n| n.index()).collect();
        j.sort_unstable();
        j
    };
    if let Some(other) = skins.find(|s| joints(s) != joints(&first)) {
        return Err(err(format!(
            "the file has {} skins with different joints (`{}`, `{}`, ...); name the one to read",
            doc.skins().count(),
            name(&first),
            name(&other)
        )));
    }
    Ok(first)
}

/// Parses glTF bytes (JSON or GLB); `dir` is where relative buffer URIs are read from.
pub fn parse_gltf(
    bytes: &[u8],
    dir: Option<&Path>,
    options: &GltfOptions,
) -> Result<GltfMotion, GltfError> {
    let mut read = |uri: &str| {
        let path = dir.unwrap_or(Path::new(".")).join(uri);
        std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))
    };
    parse_gltf_reading(bytes, &mut read, options)
}

/// The relative URIs of a glTF file's external buffers (what a reader must fetch), in order.
pub(crate) fn external_buffer_uris(bytes: &[u8]) -> Result<Vec<String>, GltfError> {
    let gltf = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| GltfError(format!("not a glTF file: {e}")))?;
    Ok(gltf
        .buffers()
        .filter_map(|b| match b.source() {
            gltf::buffer::Source::Uri(uri) if !uri.starts_with("data:") => Some(uri.to_string()),
            _ => None,
        })
        .collect())
}

/// [`parse_gltf`] with external buffers fetched by `read` (a relative URI to its bytes, or
/// why not).
pub(crate) fn parse_gltf_reading(
    bytes: &[u8],
    read: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
    options: &GltfOptions,
) -> Result<GltfMotion, GltfError> {
    let err = |s: String| GltfError(s);
    let gltf = gltf::Gltf::from_slice_without_validation(bytes)
        .map_err(|e| err(format!("not a glTF file: {e}")))?;
    let buffers = load_buffers(&gltf, read)?;
    let doc = &gltf.document;
    let skin = chosen_skin(doc, options)?;
    let nodes: Vec<gltf::Node> = doc.nodes().collect();
    let n_nodes = nodes.len();
    let mut parent = vec![None; n_nodes];
    let children: Vec<Vec<usize>> = nodes
        .iter()
        .map(|n| n.children().map(|c| c.index()).collect())
        .collect();
    for (k, c) in children.iter().enumerate() {
        for &c in c {
            parent[c] = Some(k);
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
    let hips = match &options.root_joint {
        Some(root) => (0..n_nodes)
            .find(|&k| is_joint[k] && &names[k] == root)
            .ok_or_else(|| err(format!("the skin has no joint named `{root}`")))?,
        None => hips_of(&parent, &names, &is_joint)
            .ok_or_else(|| err("the skin has no joints, or several roots".into()))?,
    };
    let mut skipped: Vec<String> = doc
        .extensions_required()
        .map(|e| format!("required extension {e} ({})", extension_reach(e)))
        .collect();
    let deforms = deforming_nodes(doc, &skin, &buffers);
    if deforms.is_none() && !options.keep_all_joints {
        skipped.push(
            "mesh weights (none readable on this skin): helper joints were told by name".into(),
        );
    }
    let kept = kept_joints(
        &children,
        &names,
        &is_joint,
        hips,
        deforms.as_deref(),
        options.keep_all_joints,
    );
    // The skeleton's nodes: the hips and the joints kept below it, breadth first, children
    // in the file's order (a node's bone ends at its first child). A node met twice (a cycle,
    // which glTF forbids) is an error, not a loop.
    let mut seen = vec![false; n_nodes];
    seen[hips] = true;
    // A node's children, last first (a stack pops them in the file's order).
    let reversed = |k: usize| {
        let mut c = children[k].clone();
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
            if kept[c] {
                order.push(c);
                node_parent.push(Some(at));
            } else {
                // A node that is no joint, or a dropped one: the joints kept below it hang
                // from the one above.
                stack.extend(reversed(c));
            }
        }
        at += 1;
    }
    let dropped_joints = (0..n_nodes)
        .filter(|&k| is_joint[k] && !order.contains(&k))
        .map(|k| names[k].clone())
        .collect();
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
    let fps = match options.fps {
        Some(f) if !(FPS_RANGE.0..=FPS_RANGE.1).contains(&f) => {
            return Err(err(format!(
                "a rate of {f} frames per second is not within {} to {}",
                FPS_RANGE.0, FPS_RANGE.1
            )));
        }
        Some(f) => f,
        None => rate_of(&animations),
    };
    let mut clips = Vec::with_capacity(animations.len());
    let mut from_feet = Vec::with_capacity(animations.len());
    let mut local = rest.clone();
    let mut pose = Pose::default();
    for a in &animations {
        if a.end - a.start > MAX_SECONDS {
            return Err(err(format!(
                "animation `{}` lasts {:.0} s (the most read is {MAX_SECONDS:.0} s)",
                a.name,
                a.end - a.start
            )));
        }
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
        let mut clip = Clip::from_poses(a.name.clone(), fps, &poses);
        if root_ground_speed(&clip) < IN_PLACE_SPEED && !options.keep_in_place {
            // In place: the travel its feet imply, unless they imply none (an idle).
            let mut moved = clip.clone();
            if travel_from_feet(&skeleton, &mut moved).is_some_and(|v| v >= IN_PLACE_SPEED) {
                clip = moved;
                from_feet.push(true);
            } else {
                from_feet.push(false);
            }
        } else {
            from_feet.push(false);
        }
        clips.push(clip);
    }
    Ok(GltfMotion {
        skeleton,
        clips,
        fps,
        dropped_joints,
        from_feet,
        skipped,
    })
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

/// The file's buffers: the GLB binary chunk, `data:` URIs, or what `read` fetches.
fn load_buffers(
    gltf: &gltf::Gltf,
    read: &mut dyn FnMut(&str) -> Result<Vec<u8>, String>,
) -> Result<Vec<Vec<u8>>, GltfError> {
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
                    read(uri).map_err(|e| GltfError(format!("buffer {}: {e}", b.index())))?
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
