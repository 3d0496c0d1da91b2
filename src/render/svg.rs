//! The SVG renderer.

use crate::ik::Chain;
use crate::skeleton::{Axis, Frames, JointAngles, JointId, Skeleton};
use glam::{DVec2, DVec3};
use std::fmt::Write;

/// What to draw.
#[derive(Debug, Clone)]
pub struct Scene<'a> {
    /// The skeleton.
    pub skeleton: &'a Skeleton,
    /// The chain (its top joint centres the reachable sphere; its effector
    /// is marked).
    pub chain: &'a Chain,
    /// The pose drawn solid.
    pub end: &'a JointAngles,
    /// The pose drawn ghosted behind it, if any.
    pub start: Option<&'a JointAngles>,
    /// The target, metres.
    pub target: Option<DVec3>,
    /// A title line.
    pub title: String,
    /// Keep-out zones to draw (the floor and boxes), if any.
    pub workspace: Option<&'a crate::workspace::Workspace>,
}

/// One of the three views: which world axes map to the page's right and up.
struct View {
    id: &'static str,
    label: &'static str,
    right: DVec3,
    up: DVec3,
}

const VIEWS: [View; 3] = [
    // From the front (standing at +x, looking back): the arm's left (+y) on
    // the page's right.
    View {
        id: "front",
        label: "front (y → right, z ↑)",
        right: DVec3::Y,
        up: DVec3::Z,
    },
    // From the arm's right side (at −y): forward (+x) on the page's right.
    View {
        id: "side",
        label: "side (x → right, z ↑)",
        right: DVec3::X,
        up: DVec3::Z,
    },
    // From above: forward (+x) up the page, the arm's left (+y) on the left.
    View {
        id: "top",
        label: "top (−y → right, x ↑)",
        right: DVec3::NEG_Y,
        up: DVec3::X,
    },
];

const PANEL_PX: f64 = 320.0;
const MARGIN_PX: f64 = 20.0;
const TITLE_PX: f64 = 30.0;

fn colour(axis: Axis) -> &'static str {
    match axis {
        Axis::Twist => "#2a9d8f",
        Axis::SwingX => "#e63946",
        Axis::SwingZ => "#457b9d",
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Joint positions and bone tips of a pose.
fn segments(sk: &Skeleton, frames: &Frames) -> Vec<(JointId, DVec3, DVec3)> {
    (0..sk.joints().len())
        .map(|i| {
            let j = JointId(i);
            (j, frames.joint(j).position_m, frames.tip(j))
        })
        .collect()
}

/// Renders the scene. Every view shares one scale, fitted so the reachable
/// sphere, both poses and the target all show.
pub fn render_svg(scene: &Scene<'_>) -> String {
    let sk = scene.skeleton;
    let end = sk.forward(scene.end);
    let start = scene.start.map(|p| sk.forward(p));
    let (mid, scale) = fit(scene, &end, start.as_ref());
    let width = MARGIN_PX + 3.0 * (PANEL_PX + MARGIN_PX);
    let height = TITLE_PX + PANEL_PX + 2.0 * MARGIN_PX + 20.0;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\" \
         font-family=\"sans-serif\" font-size=\"12\" data-scale-px-per-m=\"{scale}\">"
    );
    let _ = writeln!(
        out,
        "  <rect width=\"100%\" height=\"100%\" fill=\"white\"/>"
    );
    let _ = writeln!(
        out,
        "  <text class=\"title\" x=\"{MARGIN_PX}\" y=\"20\" font-size=\"14\">{}</text>",
        escape(&scene.title)
    );
    for (n, view) in VIEWS.iter().enumerate() {
        let panel = Panel {
            view,
            centre_px: DVec2::new(
                MARGIN_PX + n as f64 * (PANEL_PX + MARGIN_PX) + PANEL_PX / 2.0,
                TITLE_PX + MARGIN_PX + PANEL_PX / 2.0,
            ),
            mid,
            scale,
        };
        let _ = writeln!(out, "  <g class=\"view\" id=\"{}\">", view.id);
        panel.frame(&mut out, scene, &end);
        if let Some(w) = scene.workspace {
            panel.zones(&mut out, w);
        }
        if let Some(s) = &start {
            panel.bones(&mut out, sk, s, "start", "#c8c8c8", 4.0);
        }
        panel.bones(&mut out, sk, &end, "end", "#333", 5.0);
        panel.joints_and_axes(&mut out, scene, &end);
        panel.effector_and_target(&mut out, scene, &end);
        let _ = writeln!(out, "  </g>");
    }
    let ly = height - 10.0;
    let _ = writeln!(
        out,
        "  <text x=\"{MARGIN_PX}\" y=\"{ly}\" fill=\"#555\">grey: start pose · black: end pose · dashed: reachable sphere · red ×: target · axes: <tspan fill=\"#2a9d8f\">twist</tspan> <tspan fill=\"#e63946\">swing_x</tspan> <tspan fill=\"#457b9d\">swing_z</tspan></text>"
    );
    let _ = writeln!(out, "</svg>");
    out
}

/// One scale for every view, fitted to what moves (both poses and the
/// target); the reachable sphere is clipped to the panels. Returns the
/// point at the panels' centres and the scale, pixels per metre.
fn fit(scene: &Scene<'_>, end: &Frames, start: Option<&Frames>) -> (DVec3, f64) {
    let mut points: Vec<DVec3> = Vec::new();
    for f in std::iter::once(end).chain(start) {
        for (_, a, b) in segments(scene.skeleton, f) {
            points.push(a);
            points.push(b);
        }
    }
    points.extend(scene.target);
    let centroid = points.iter().copied().sum::<DVec3>() / points.len().max(1) as f64;
    let mut half = 0.05f64;
    for p in &points {
        half = half.max((*p - centroid).abs().max_element());
    }
    let half = half * 1.15;
    (centroid, (PANEL_PX / 2.0 - 10.0) / half)
}

/// One of the three views: where its panel is and how it projects.
struct Panel<'v> {
    view: &'v View,
    /// The panel's centre, pixels.
    centre_px: DVec2,
    /// The world point drawn at the centre.
    mid: DVec3,
    /// Pixels per metre.
    scale: f64,
}

impl Panel<'_> {
    /// The keep-out zones: the floor as a line (in the views that look at
    /// it side on), each box as the rectangle it projects to.
    fn zones(&self, out: &mut String, w: &crate::workspace::Workspace) {
        let id = self.view.id;
        if let Some(z) = w.floor_z_m {
            if self.view.up.z.abs() > 0.5 {
                let y = self.project(DVec3::new(self.mid.x, self.mid.y, z)).y;
                let (x0, x1) = (
                    self.centre_px.x - PANEL_PX / 2.0,
                    self.centre_px.x + PANEL_PX / 2.0,
                );
                let _ = writeln!(
                    out,
                    "    <line class=\"floor\" clip-path=\"url(#clip-{id})\" x1=\"{x0}\" y1=\"{y}\" x2=\"{x1}\" y2=\"{y}\" stroke=\"#8d6e63\" stroke-width=\"2\"/>"
                );
            }
        }
        for b in &w.boxes {
            let corners = (0..8).map(|i| {
                DVec3::new(
                    if i & 1 == 0 { b.min_m.x } else { b.max_m.x },
                    if i & 2 == 0 { b.min_m.y } else { b.max_m.y },
                    if i & 4 == 0 { b.min_m.z } else { b.max_m.z },
                )
            });
            let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
            for c in corners {
                let p = self.project(c);
                lo = lo.min(p);
                hi = hi.max(p);
            }
            let _ = writeln!(
                out,
                "    <rect class=\"keepout\" data-zone=\"{}\" clip-path=\"url(#clip-{id})\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#e6394633\" stroke=\"#e63946\"/>",
                escape(&b.name),
                lo.x,
                lo.y,
                hi.x - lo.x,
                hi.y - lo.y
            );
        }
    }

    fn project(&self, p: DVec3) -> DVec2 {
        let d = p - self.mid;
        DVec2::new(
            self.centre_px.x + d.dot(self.view.right) * self.scale,
            self.centre_px.y - d.dot(self.view.up) * self.scale,
        )
    }

    /// The panel, its label and the reachable sphere.
    fn frame(&self, out: &mut String, scene: &Scene<'_>, end: &Frames) {
        let id = self.view.id;
        let (x0, y0) = (
            self.centre_px.x - PANEL_PX / 2.0,
            self.centre_px.y - PANEL_PX / 2.0,
        );
        let _ = writeln!(out, "    <clipPath id=\"clip-{id}\"><rect x=\"{x0}\" y=\"{y0}\" width=\"{PANEL_PX}\" height=\"{PANEL_PX}\"/></clipPath>");
        let _ = writeln!(out, "    <rect class=\"panel\" x=\"{x0}\" y=\"{y0}\" width=\"{PANEL_PX}\" height=\"{PANEL_PX}\" fill=\"#fafafa\" stroke=\"#ccc\"/>");
        let _ = writeln!(
            out,
            "    <text x=\"{x0}\" y=\"{}\">{}</text>",
            y0 + PANEL_PX + 16.0,
            escape(self.view.label)
        );
        let c = self.project(end.joint(scene.chain.top_joint()).position_m);
        let _ = writeln!(
            out,
            "    <circle class=\"reach\" clip-path=\"url(#clip-{id})\" cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"none\" stroke=\"#bbb\" stroke-dasharray=\"4 3\"/>",
            c.x,
            c.y,
            scene.chain.reach_m() * self.scale
        );
    }

    /// Every bone of a pose.
    fn bones(
        &self,
        out: &mut String,
        sk: &Skeleton,
        frames: &Frames,
        class: &str,
        stroke: &str,
        width: f64,
    ) {
        for (j, a, b) in segments(sk, frames) {
            let (pa, pb) = (self.project(a), self.project(b));
            let _ = writeln!(
                out,
                "    <line class=\"bone {class}\" data-joint=\"{}\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{stroke}\" stroke-width=\"{width}\" stroke-linecap=\"round\"/>",
                escape(&sk.joint(j).name),
                pa.x,
                pa.y,
                pb.x,
                pb.y
            );
        }
    }

    /// The end pose's joints, and each DOF's axis: a short segment through
    /// the joint, in the axis's world direction where its rotation applies.
    fn joints_and_axes(&self, out: &mut String, scene: &Scene<'_>, end: &Frames) {
        let sk = scene.skeleton;
        for (j, a, _) in segments(sk, end) {
            let p = self.project(a);
            let _ = writeln!(out, "    <circle class=\"joint\" data-joint=\"{}\" cx=\"{}\" cy=\"{}\" r=\"3.5\" fill=\"#f4a261\" stroke=\"#333\"/>", escape(&sk.joint(j).name), p.x, p.y);
            let frame = end.joint(j);
            let joint = sk.joint(j);
            let parent_rot = joint
                .parent
                .map_or(glam::DQuat::IDENTITY, |pj| end.joint(pj).rotation);
            let mut rot = parent_rot * joint.rest;
            for (k, dof) in sk.dofs_of(j).iter().enumerate() {
                let axis = rot * dof.axis.unit();
                let tip = self.project(frame.position_m + axis * 0.04);
                let _ = writeln!(
                    out,
                    "    <line class=\"axis {}\" data-dof=\"{}\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"2\"/>",
                    dof.axis.name(),
                    escape(&dof.name),
                    p.x,
                    p.y,
                    tip.x,
                    tip.y,
                    colour(dof.axis)
                );
                rot *= dof
                    .axis
                    .rotation(scene.end.get(crate::skeleton::DofId(joint.dofs.start + k)));
            }
        }
    }

    /// The end effector, and the target as a red ×.
    fn effector_and_target(&self, out: &mut String, scene: &Scene<'_>, end: &Frames) {
        let e = self.project(scene.chain.effector_m(end));
        let _ = writeln!(
            out,
            "    <circle class=\"effector\" cx=\"{}\" cy=\"{}\" r=\"4\" fill=\"#333\"/>",
            e.x, e.y
        );
        if let Some(t) = scene.target {
            let p = self.project(t);
            let _ = writeln!(
                out,
                "    <g class=\"target\" data-x=\"{}\" data-y=\"{}\"><line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#d62828\" stroke-width=\"2\"/><line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#d62828\" stroke-width=\"2\"/></g>",
                p.x, p.y, p.x - 7.0, p.y - 7.0, p.x + 7.0, p.y + 7.0, p.x - 7.0, p.y + 7.0, p.x + 7.0, p.y - 7.0
            );
        }
    }
}
