//! `--keep-all-joints`, `--root-joint`, `--skin`, `--keep-in-place`: how a glTF file is read.

use bevy_motion_graph::formats::gltf::GltfOptions;

/// How a `.glb`/`.gltf` file is read as motion.
#[derive(clap::Args, Default)]
pub(crate) struct GltfArgs {
    /// Keep every joint of a glTF skin, a control rig's helper bones included (by default
    /// joints that weight no vertex, or whose names say they are controls, IK targets or poles,
    /// are dropped).
    #[arg(long)]
    keep_all_joints: bool,
    /// The glTF joint whose motion is the root's (default: the hips, above the two thighs).
    #[arg(long)]
    root_joint: Option<String>,
    /// The glTF skin to read, by name (default: the first).
    #[arg(long)]
    skin: Option<String>,
    /// Leave glTF clips made in place as they are (by default a clip whose hips never travel
    /// gets the travel its planted feet imply, so the character walks instead of sliding).
    #[arg(long)]
    keep_in_place: bool,
}

impl GltfArgs {
    pub(crate) fn options(&self) -> GltfOptions {
        GltfOptions {
            skin: self.skin.clone(),
            root_joint: self.root_joint.clone(),
            keep_all_joints: self.keep_all_joints,
            fps: None,
            keep_in_place: self.keep_in_place,
        }
    }
}
