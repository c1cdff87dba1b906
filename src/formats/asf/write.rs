//! Writing an [`Asf`] back as `.asf` text.

use super::{AngleUnit, Asf};
use std::fmt::Write as _;

fn join3(v: [f64; 3]) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

/// Writes a skeleton as `.asf` text that [`parse_asf`](super::parse_asf) reads back to the same skeleton.
pub fn write_asf(skeleton: &Asf) -> String {
    let mut s = String::with_capacity(8 * 1024);
    let _ = writeln!(s, "# ASF written by bevy_motion_graph");
    if !skeleton.version.is_empty() {
        let _ = writeln!(s, ":version {}", skeleton.version);
    }
    if !skeleton.name.is_empty() {
        let _ = writeln!(s, ":name {}", skeleton.name);
    }
    let u = &skeleton.units;
    let angle = match u.angle {
        AngleUnit::Degrees => "deg",
        AngleUnit::Radians => "rad",
    };
    let _ = writeln!(
        s,
        ":units\n  mass {}\n  length {}\n  angle {angle}",
        u.mass, u.length
    );
    if !skeleton.documentation.is_empty() {
        let _ = writeln!(s, ":documentation");
        for l in skeleton.documentation.lines() {
            let _ = writeln!(s, "   {l}");
        }
    }
    let r = &skeleton.root;
    let order: Vec<String> = r.order.iter().map(|d| d.token().to_uppercase()).collect();
    let _ = writeln!(
        s,
        ":root\n   order {}\n   axis {}\n   position {}\n   orientation {}",
        order.join(" "),
        r.axis,
        join3(r.position),
        join3(r.orientation)
    );
    let _ = writeln!(s, ":bonedata");
    for b in &skeleton.bones {
        let _ = writeln!(s, "  begin");
        if let Some(id) = b.id {
            let _ = writeln!(s, "     id {id}");
        }
        let _ = writeln!(s, "     name {}", b.name);
        let _ = writeln!(s, "     direction {}", join3(b.direction));
        let _ = writeln!(s, "     length {}", b.length);
        let _ = writeln!(s, "     axis {} {}", join3(b.axis), b.axis_order);
        if !b.dof.is_empty() {
            let dof: Vec<&str> = b.dof.iter().map(|d| d.token()).collect();
            let _ = writeln!(s, "    dof {}", dof.join(" "));
        }
        for (k, (lo, hi)) in b.limits.iter().enumerate() {
            let lead = if k == 0 { "    limits" } else { "          " };
            let _ = writeln!(s, "{lead} ({lo} {hi})");
        }
        for (k, v) in &b.extra {
            let _ = writeln!(s, "     {k} {v}");
        }
        let _ = writeln!(s, "  end");
    }
    let _ = writeln!(s, ":hierarchy\n  begin");
    for (p, children) in &skeleton.hierarchy {
        let parent = p.map_or("root", |p| skeleton.bones[p].name.as_str());
        let names: Vec<&str> = children
            .iter()
            .map(|&c| skeleton.bones[c].name.as_str())
            .collect();
        let _ = writeln!(s, "    {parent} {}", names.join(" "));
    }
    let _ = writeln!(s, "  end");
    s
}
