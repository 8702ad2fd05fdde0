//! Figures rendered for real (issue 5): each file exists, SVG parses as XML and holds the
//! expected series, PNG decodes to the stated size with the series' colours in it; the
//! text-free path (no font) draws no text at all.

use nosecap::analysis::plot::{self, ScatterPoint};
use nosecap::analysis::search::SearchOptions;
use nosecap::analysis::sweep::{self, Axis};
use nosecap::config::builtin_case;
use std::path::Path;

fn svg(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text
}

fn elements<'a>(doc: &'a roxmltree::Document, tag: &str) -> Vec<roxmltree::Node<'a, 'a>> {
    doc.descendants().filter(|n| n.has_tag_name(tag)).collect()
}

fn texts(doc: &roxmltree::Document) -> String {
    elements(doc, "text")
        .iter()
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join("|")
}

/// Points of a polyline, in pixels.
fn points(n: &roxmltree::Node) -> Vec<(f64, f64)> {
    n.attribute("points")
        .unwrap_or("")
        .split_whitespace()
        .filter_map(|p| {
            let (x, y) = p.split_once(',')?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect()
}

/// Decode a PNG: (width, height, RGB pixels).
fn png(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(channels >= 3, "{:?}", info.color_type);
    let px = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

fn has_colour(px: &[[u8; 3]], rgb: [u8; 3]) -> usize {
    px.iter().filter(|p| **p == rgb).count()
}

#[test]
fn trajectory_figure_draws_the_pack_the_cap_and_the_clearance() {
    let dir = tempfile::tempdir().unwrap();
    let case = builtin_case("run0464_proximity").unwrap();
    let (samples, summary) = nosecap::analysis::trace::run_with_samples(&case).unwrap();
    assert_eq!(samples.len(), 42);
    let f = dir.path().join("fig3.svg");
    plot::trajectory_figure(&case, &samples, &summary, &f).unwrap();
    let text = svg(&f);
    let doc = roxmltree::Document::parse(&text).unwrap();
    let root = doc.root_element();
    assert_eq!(root.attribute("width"), Some("1400"));
    assert_eq!(root.attribute("height"), Some("760"));
    let lines = elements(&doc, "polyline");
    // The pack outline (closed: its vertices and the first again), drawn filled and edged.
    let pack = case.vehicle.envelope.outline().vertices().len() + 1;
    assert!(lines.iter().any(|n| points(n).len() == pack));
    assert!(!elements(&doc, "polygon").is_empty());
    // The base line P-Q at each drawn instant: 2-point polylines, at least SNAPSHOTS of them.
    let two = lines.iter().filter(|n| points(n).len() == 2).count();
    assert!(two >= plot::SNAPSHOTS, "{two}");
    // The corner path: one point per sample.
    assert!(lines.iter().any(|n| points(n).len() == samples.len()));
    // The clearance curve: every checked sample; the figure shows it up to at least 0.4 m.
    let data = plot::TrajectoryData::new(&case, &samples, &summary, None).unwrap();
    let checking: Vec<f64> = samples
        .iter()
        .filter(|s| s.checking)
        .map(|s| s.clearance_m)
        .collect();
    assert_eq!(data.clearance.len(), checking.len());
    let near = checking.iter().filter(|c| **c <= 0.4).count();
    assert!(
        near > 5 && lines.iter().any(|n| points(n).len() >= near),
        "{near}"
    );
    if plot::font().is_some() {
        let t = texts(&doc);
        for want in [
            "drogue pack outline",
            "cap base P-Q",
            "clearance",
            "elapsed time, s",
        ] {
            assert!(t.contains(want), "{want} missing in {t}");
        }
        // The contact is labelled with its time.
        let contact = summary
            .contact
            .expect("run 0464 at 76 ft/s touches with the afterbody");
        assert!(
            t.contains(&format!("contact at {:.4} s", contact.elapsed_s)),
            "{t}"
        );
    }
    // PNG: the stated size, the pack's fill and the contact marker's colour present.
    let p = dir.path().join("fig3.png");
    plot::trajectory_figure(&case, &samples, &summary, &p).unwrap();
    let (w, h, px) = png(&p);
    assert_eq!((w, h), (1400, 760));
    assert!(has_colour(&px, [222, 226, 236]) > 1000, "pack fill");
    assert!(has_colour(&px, [200, 30, 30]) > 10, "contact marker");
}

#[test]
fn text_free_figures_draw_no_text() {
    let dir = tempfile::tempdir().unwrap();
    let case = builtin_case("run0464_sled").unwrap();
    let (samples, summary) = nosecap::analysis::trace::run_with_samples(&case).unwrap();
    let f = dir.path().join("plain.svg");
    plot::trajectory_figure_text_free(&case, &samples, &summary, &f).unwrap();
    let text = svg(&f);
    let doc = roxmltree::Document::parse(&text).unwrap();
    assert!(elements(&doc, "text").is_empty());
    assert!(elements(&doc, "polyline").len() > 10);
    let p = dir.path().join("plain.png");
    plot::trajectory_figure_text_free(&case, &samples, &summary, &p).unwrap();
    assert_eq!(png(&p).0, 1400);
}

fn small_sweep(axes: &[&str]) -> sweep::Sweep {
    let case = builtin_case("run0464_proximity").unwrap();
    let axes: Vec<Axis> = axes.iter().map(|a| Axis::parse(a).unwrap()).collect();
    let o = SearchOptions {
        delta_v_lo_mps: 5.0,
        delta_v_hi_mps: 45.0,
        tolerance_mps: 0.01,
        margin_m: 0.0,
        scan_points: 9,
    };
    sweep::run(&case, &axes, &o, &|| {}).unwrap()
}

#[test]
fn sweep_figures_draw_every_grid_point() {
    let dir = tempfile::tempdir().unwrap();
    // One axis: one curve through every found minimum.
    let s1 = small_sweep(&["angle_of_attack_deg=60:90:4"]);
    let f = dir.path().join("curve.svg");
    plot::sweep_figure(&s1, &f).unwrap();
    let text = svg(&f);
    let doc = roxmltree::Document::parse(&text).unwrap();
    assert!(elements(&doc, "polyline")
        .iter()
        .any(|n| points(n).len() == 4));
    assert!(elements(&doc, "circle").len() >= 4);
    if plot::font().is_some() {
        assert!(texts(&doc).contains("angle_of_attack_deg"));
    }
    // Two axes, the second short: one curve per value of it.
    let s2 = small_sweep(&["angle_of_attack_deg=60:90:4", "free_flight=0:1:2"]);
    let f = dir.path().join("family.svg");
    plot::sweep_figure(&s2, &f).unwrap();
    let doc_text = svg(&f);
    let doc = roxmltree::Document::parse(&doc_text).unwrap();
    let curves = elements(&doc, "polyline")
        .iter()
        .filter(|n| points(n).len() == 4)
        .count();
    assert!(curves >= 2, "{curves}");
    if plot::font().is_some() {
        let t = texts(&doc);
        assert!(
            t.contains("free_flight = 0") && t.contains("free_flight = 1"),
            "{t}"
        );
    }
    // Two axes, the second long: a colour map, one cell per grid point.
    let s3 = small_sweep(&[
        "angle_of_attack_deg=70:90:2",
        "dynamic_pressure_psf=150:250:6",
    ]);
    let f = dir.path().join("map.svg");
    plot::sweep_figure(&s3, &f).unwrap();
    let doc_text = svg(&f);
    let doc = roxmltree::Document::parse(&doc_text).unwrap();
    // Cells + the 64-step colour bar + the background.
    assert!(
        elements(&doc, "rect").len() >= 12 + 64,
        "{}",
        elements(&doc, "rect").len()
    );
    let p = dir.path().join("map.png");
    plot::sweep_figure(&s3, &p).unwrap();
    let (w, h, _) = png(&p);
    assert_eq!((w, h), (1000, 720));
    // Text-free.
    let f = dir.path().join("map_plain.svg");
    plot::sweep_figure_text_free(&s3, &f).unwrap();
    let plain = svg(&f);
    assert!(!plain.contains("<text"));
    // Three axes cannot be drawn.
    let s4 = small_sweep(&[
        "alpha_deg=70:80:2",
        "free_flight=0:1:2",
        "mass_kg=130:140:2",
    ]);
    let e = plot::sweep_figure(&s4, &dir.path().join("x.svg")).unwrap_err();
    assert!(e.to_string().contains("one or two"), "{e}");
}

#[test]
fn dispersion_scatter_marks_contacts() {
    let dir = tempfile::tempdir().unwrap();
    let pts: Vec<ScatterPoint> = (0..50)
        .map(|i| ScatterPoint {
            x: 20.0 + i as f64 * 0.1,
            min_clearance_m: -0.05 + i as f64 * 0.002,
            contact: i < 25,
        })
        .collect();
    let f = dir.path().join("scatter.svg");
    plot::dispersion_figure(&pts, "delta_v_mps", "test campaign", &f).unwrap();
    let text = svg(&f);
    let doc = roxmltree::Document::parse(&text).unwrap();
    // 25 cleared dots (plus one in the legend when there is text).
    let circles = elements(&doc, "circle").len();
    let legend = usize::from(plot::font().is_some());
    assert_eq!(circles, 25 + legend);
    if plot::font().is_some() {
        let t = texts(&doc);
        assert!(
            t.contains("contact (25)") && t.contains("cleared (25)"),
            "{t}"
        );
    }
    let p = dir.path().join("scatter.png");
    plot::dispersion_figure(&pts, "delta_v_mps", "test campaign", &p).unwrap();
    let (w, h, px) = png(&p);
    assert_eq!((w, h), (1000, 720));
    assert!(has_colour(&px, [200, 30, 30]) > 25);
}

#[test]
fn bad_figure_paths_are_refused() {
    let case = builtin_case("run0464_sled").unwrap();
    let (samples, summary) = nosecap::analysis::trace::run_with_samples(&case).unwrap();
    let e = plot::trajectory_figure(&case, &samples, &summary, Path::new("f.jpg")).unwrap_err();
    assert!(e.to_string().contains(".svg or .png"), "{e}");
    let e = plot::trajectory_figure(&case, &samples, &summary, Path::new("/no/such/dir/f.svg"))
        .unwrap_err();
    assert!(e.to_string().contains("does not exist"), "{e}");
}
