//! What `config/nosecap.rviz` shows, drawn without RViz: the node's `markers` (and `/tf`, which
//! places the markers of the `nose_cap` frame) seen as the configuration's camera sees them,
//! from -y onto the pitch plane of the fixed frame `booster` (x to the right, z up), on RViz's
//! dark background with its grid. Every line, point and colour comes from the markers
//! themselves; nothing is recomputed from the model. `nosecap bag view` draws it from a bag.

use super::AnalysisError;
use crate::msgs::geometry_msgs::{Point, Transform};
use crate::msgs::visualization_msgs::{Marker, MarkerArray};
use plotters::prelude::*;
use std::path::Path;

/// One published step: its markers and the `booster -> nose_cap` transform then.
#[derive(Debug, Clone)]
pub struct ViewStep {
    pub markers: MarkerArray,
    pub cap: Option<Transform>,
}

/// A point of `frame` in the fixed frame: `booster` as it is, `nose_cap` through `cap`.
fn to_fixed(p: &Point, frame: &str, fixed: &str, cap: Option<&Transform>) -> Option<(f64, f64)> {
    if frame == fixed {
        return Some((p.x, p.z));
    }
    let t = cap?;
    let q = &t.rotation;
    // v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z) of the unit quaternion.
    let (ux, uy, uz, w) = (q.x, q.y, q.z, q.w);
    let (vx, vy, vz) = (p.x, p.y, p.z);
    let (cx, cy, cz) = (uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx);
    let (dx, dy, dz) = (uy * cz - uz * cy, uz * cx - ux * cz, ux * cy - uy * cx);
    let x = vx + 2.0 * (w * cx + dx) + t.translation.x;
    let _y = vy + 2.0 * (w * cy + dy) + t.translation.y;
    let z = vz + 2.0 * (w * cz + dz) + t.translation.z;
    Some((x, z))
}

fn color(m: &Marker, alpha: f64) -> RGBAColor {
    let c = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    RGBColor(c(m.color.r), c(m.color.g), c(m.color.b)).mix(alpha * f64::from(m.color.a))
}

/// Draw `steps` into `path` (.png): the cap's outline and tracked points at every `every`-th
/// step and the last (fading from early to late), the pack, the last step's trail and contact
/// point. `fixed` is the fixed frame (`booster`).
pub fn rviz_view_figure(
    steps: &[ViewStep],
    fixed: &str,
    every: usize,
    title: &str,
    path: &Path,
) -> Result<(), AnalysisError> {
    let err = |message: String| AnalysisError::Plot {
        path: path.display().to_string(),
        message,
    };
    let last = steps
        .last()
        .ok_or_else(|| err("no markers to draw (the bag has no /markers message)".into()))?;
    // Which steps show the cap: every `every`-th, and the last.
    let every = every.max(1);
    let shown: Vec<&ViewStep> = steps
        .iter()
        .enumerate()
        .filter(|(i, _)| i % every == 0 || *i + 1 == steps.len())
        .map(|(_, s)| s)
        .collect();
    // Every drawn point in the fixed frame, for the view's extent.
    let mut pts = Vec::new();
    for s in &shown {
        for m in &s.markers.markers {
            if m.action != Marker::ADD {
                continue;
            }
            let f = &m.header.frame_id;
            pts.extend(
                m.points
                    .iter()
                    .filter_map(|p| to_fixed(p, f, fixed, s.cap.as_ref())),
            );
            if m.points.is_empty() {
                pts.extend(to_fixed(&m.pose.position, f, fixed, s.cap.as_ref()));
            }
        }
    }
    if pts.is_empty() {
        return Err(err(format!(
            "no marker point is in (or placed into) frame {fixed}"
        )));
    }
    let (mut x0, mut x1, mut z0, mut z1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, z) in &pts {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        z0 = z0.min(*z);
        z1 = z1.max(*z);
    }
    let pad = 0.08 * (x1 - x0).max(z1 - z0).max(0.5);
    let (x0, x1, z0, z1) = (x0 - pad, x1 + pad, z0 - pad, z1 + pad);
    // Equal scales on both axes, as a camera sees them.
    let width = 1200u32;
    let height =
        ((f64::from(width) - 80.0) * (z1 - z0) / (x1 - x0) + 90.0).clamp(300.0, 1400.0) as u32;
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    let s = |e: &dyn std::fmt::Display| err(e.to_string());
    root.fill(&RGBColor(48, 48, 48)).map_err(|e| s(&e))?;
    let text = super::plot::font().is_some();
    let mut chart = ChartBuilder::on(&root)
        .margin(20)
        .caption(
            if text { title } else { "" },
            ("sans-serif", 20).into_font().color(&WHITE),
        )
        .build_cartesian_2d(x0..x1, z0..z1)
        .map_err(|e| s(&e))?;
    let grid = RGBColor(160, 160, 164).mix(0.35);
    let mut g = (x0 / 0.5).floor() * 0.5;
    while g <= x1 {
        chart
            .draw_series(LineSeries::new([(g, z0), (g, z1)], grid))
            .map_err(|e| s(&e))?;
        g += 0.5;
    }
    let mut g = (z0 / 0.5).floor() * 0.5;
    while g <= z1 {
        chart
            .draw_series(LineSeries::new([(x0, g), (x1, g)], grid))
            .map_err(|e| s(&e))?;
        g += 0.5;
    }
    let n = shown.len().max(1) as f64;
    for (k, step) in shown.iter().enumerate() {
        let is_last = std::ptr::eq(*step, last);
        let fade = if is_last {
            1.0
        } else {
            0.25 + 0.5 * k as f64 / n
        };
        for m in &step.markers.markers {
            if m.action != Marker::ADD {
                continue;
            }
            let f = &m.header.frame_id;
            let cap = step.cap.as_ref();
            let p: Vec<(f64, f64)> = m
                .points
                .iter()
                .filter_map(|p| to_fixed(p, f, fixed, cap))
                .collect();
            let moving = f != fixed;
            match m.r#type {
                Marker::LINE_STRIP if moving || is_last => {
                    let width = ((m.scale.x * 1000.0).round() as u32).clamp(1, 4);
                    let c = color(m, if moving { fade } else { 1.0 });
                    chart
                        .draw_series(LineSeries::new(p, c.stroke_width(width)))
                        .map_err(|e| s(&e))?;
                }
                Marker::SPHERE_LIST if moving || is_last => {
                    let c = color(m, fade);
                    chart
                        .draw_series(p.into_iter().map(|q| Circle::new(q, 4, c.filled())))
                        .map_err(|e| s(&e))?;
                }
                Marker::SPHERE if is_last => {
                    if let Some(q) = to_fixed(&m.pose.position, f, fixed, cap) {
                        let c = color(m, 1.0);
                        chart
                            .draw_series([Circle::new(q, 9, c.filled())])
                            .map_err(|e| s(&e))?;
                    }
                }
                _ => {}
            }
        }
    }
    root.present().map_err(|e| s(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::geometry_msgs::{Quaternion, Vector3};

    #[test]
    fn nose_cap_points_are_placed_by_the_transform() {
        // 90 deg nose-up is a rotation of -90 deg about y: x goes to +z.
        let t = Transform {
            translation: Vector3::new(1.0, 0.0, 2.0),
            rotation: Quaternion::about_y(-std::f64::consts::FRAC_PI_2),
        };
        let (x, z) = to_fixed(&Point::new(1.0, 0.0, 0.0), "nose_cap", "booster", Some(&t)).unwrap();
        assert!(
            (x - 1.0).abs() < 1e-12 && (z - 3.0).abs() < 1e-12,
            "{x} {z}"
        );
        assert_eq!(
            to_fixed(&Point::new(0.5, 0.0, -0.5), "booster", "booster", None),
            Some((0.5, -0.5))
        );
        assert_eq!(
            to_fixed(&Point::new(0.5, 0.0, -0.5), "nose_cap", "booster", None),
            None
        );
    }
}
