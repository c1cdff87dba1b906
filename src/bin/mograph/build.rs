//! `mograph build` and `heatmap`: graphs from a database, with a progress bar.

use crate::{Failure, GraphArgs};
use bevy_motion_graph::database::Database;
use bevy_motion_graph::graph::{
    BuildOptions, HeatmapOptions, MotionGraph, build_graph_with, write_heatmap,
};
use bevy_motion_graph::motion::speed_histogram;
use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

pub(crate) fn progress_bar(message: &'static str) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent}% {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(message);
    bar
}

pub(crate) fn build_with_bar(args: &GraphArgs) -> Result<(Database, MotionGraph, f64), Failure> {
    let t = Instant::now();
    let db = args.load()?;
    let parse = t.elapsed().as_secs_f64();
    let bar = progress_bar("building");
    let mut options = BuildOptions {
        progress: Some(&mut |p| bar.set_position((p * 1000.0) as u64)),
        ..Default::default()
    };
    if let Some(threads) = args.threads {
        options.threads = usize::from(threads);
    }
    if let Some(mib) = args.stream_memory {
        options.stream_memory = mib as usize * (1 << 20);
    }
    let graph = build_graph_with(&db, &args.params(&db), options).map_err(|e| {
        Failure(format!(
            "{}: {e}",
            args.db()
                .map(|d| d.display().to_string())
                .unwrap_or_default()
        ))
    })?;
    bar.finish_and_clear();
    Ok((db, graph, parse))
}

pub(crate) fn build(args: &GraphArgs, out: Option<&Path>, json: bool) -> Result<String, Failure> {
    let (db, mut graph, parse) = build_with_bar(args)?;
    let dir = args.db()?;
    graph.source = Some(std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf()));
    if let Some(out) = out {
        graph
            .save(out)
            .map_err(|e| Failure(format!("{}: {e}", out.display())))?;
    }
    let r = &graph.report;
    let s = &r.seconds;
    let unit = db.bvh.as_ref().map(|b| b.unit.clone());
    let clips_kept: Vec<_> = graph
        .clips
        .iter()
        .zip(graph.frames_kept_per_clip())
        .map(|(c, kept)| serde_json::json!({"name": c.name, "frames": c.frames, "kept": kept}))
        .collect();
    // Speed histograms of every frame and of the frames the graph keeps (descriptors).
    let edges = [0.3f32, 0.9, 1.5, 2.2, 3.0, 4.0];
    let source: Vec<f32> = graph.frame_motion.iter().map(|m| m.speed).collect();
    let starts = graph.clip_starts();
    let kept: Vec<f32> = (0..graph.nodes.len())
        .flat_map(|n| graph.node_frame_motion(&starts, n).iter().map(|m| m.speed))
        .collect();
    let motion = serde_json::json!({
        "speed_bins_m_s": edges,
        "source": speed_histogram(&source, &edges),
        "kept": speed_histogram(&kept, &edges),
        "jump_nodes": graph.motion.iter().filter(|m| m.is_jump()).count(),
        "still_nodes": graph.motion.iter().filter(|m| m.still > 0.5).count(),
    });
    let value = serde_json::json!({
        "fps": db.fps(),
        "bvh_unit": unit,
        "clips": r.clips,
        "frames": r.frames,
        "nodes": graph.nodes.len(),
        "edges": graph.edges.len(),
        "transitions": graph.transition_count(),
        "nodes_in_scc": r.nodes_in_scc,
        "nodes_removed": r.nodes_removed,
        "edges_removed": r.edges_removed,
        "nodes_before_scc": r.nodes_before_scc,
        "frames_kept": r.frames_kept,
        "pairs_compared": r.pairs_compared,
        "local_minima": r.local_minima,
        "candidates": r.candidates,
        "pruned_close": r.pruned_close,
        "threshold": r.threshold,
        "bridges": graph.bridge_count(),
        "clips_kept": clips_kept,
        "motion": motion,
        "seconds": {
            "parse": parse,
            "fk": s.fk,
            "distance": s.distance,
            "graph": s.graph,
            "prune": s.prune,
            "total": parse + s.total,
        },
    });
    if json {
        return Ok(crate::json_line(value));
    }
    let clips_quarter = graph
        .clips
        .iter()
        .zip(graph.frames_kept_per_clip())
        .filter(|(c, kept)| *kept * 4 >= c.frames as usize)
        .count();
    let source = match &unit {
        Some(u) => format!(
            "BVH in {u}, {} fps, window {} frames\n",
            db.fps(),
            graph.params.window
        ),
        None => String::new(),
    };
    Ok(source
        + &format!(
            "{} clips, {} frames -> {} nodes, {} edges ({} transitions, {} of them bridges); pruned {} nodes outside the largest SCC\nkept {} frames ({:.1} %); {} of {} clips keep at least a quarter of their frames\nthreshold {:.6}, {} local minima, {} candidates, {} dropped as too close\nseconds: parse {:.3}, fk {:.3}, distance {:.3}, graph {:.3}, prune {:.3}, total {:.3}\n",
            r.clips,
            r.frames,
            graph.nodes.len(),
            graph.edges.len(),
            graph.transition_count(),
            graph.bridge_count(),
            r.nodes_removed,
            r.frames_kept,
            r.frames_kept as f64 / r.frames.max(1) as f64 * 100.0,
            clips_quarter,
            r.clips,
            r.threshold,
            r.local_minima,
            r.candidates,
            r.pruned_close,
            parse,
            s.fk,
            s.distance,
            s.graph,
            s.prune,
            parse + s.total
        ))
}

pub(crate) fn heatmap(args: &GraphArgs, out: &Path, size: usize) -> Result<String, Failure> {
    let (db, graph, _) = build_with_bar(args)?;
    let (w, h) = write_heatmap(
        &db,
        &args.params(&db),
        Some(&graph),
        out,
        &HeatmapOptions { size },
    )
    .map_err(|e| Failure(format!("{}: cannot write: {e}", out.display())))?;
    Ok(format!(
        "wrote {} ({w}x{h}, {} transitions marked)\n",
        out.display(),
        graph.transition_count()
    ))
}
