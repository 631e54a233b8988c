//! `lantern probe` and solo: the probe's terms add up exactly to the reference's pixel and
//! each term is the light model's formula; renders lit by one light each add up to the full
//! render.

use crate::common::lantern;
use glam::DVec3;
use lantern::reference::{Probe, Tracer};
use lantern::scene::SceneFile;
use lantern::scene::view::{SceneView, ViewOptions};
use lantern::shading::linear_to_srgb8;

fn temp_dir(name: &str) -> crate::common::Scratch {
    crate::common::Scratch::new(&format!("probe-{name}"))
}

fn default_view() -> SceneView {
    let mut scene = SceneFile::from_ron_str(lantern::DEFAULT_SCENE_RON, "default").unwrap().to_scene();
    SceneView::extract(&mut scene, &ViewOptions::default()).unwrap()
}

#[test]
fn the_probe_adds_up_to_the_reference_pixel_exactly() {
    let view = default_view();
    let (width, height) = (64, 36);
    let tracer = Tracer::new(&view, width, height);
    let image = tracer.render().to_linear_image().to_srgb8();
    let mut surfaces = 0;
    for y in 0..height {
        for x in 0..width {
            let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let probe = tracer.probe(px, py);
            let (traced, _) = tracer.trace(px, py);
            assert_eq!(probe.color(), traced, "pixel {x},{y}: the probe's colour is the reference's, to the bit");
            if let Probe::Surface(s) = &probe {
                surfaces += 1;
                let mut sum = DVec3::ZERO;
                for terms in s.lights.iter().filter(|t| t.reaches) {
                    sum += terms.ambient + terms.diffuse + terms.specular;
                }
                assert_eq!(s.emissive + sum, s.total, "pixel {x},{y}: the terms add up to the total exactly");
            }
            let srgb = [probe.color().x, probe.color().y, probe.color().z].map(linear_to_srgb8);
            assert_eq!(srgb, image.get_pixel(x, y).0[..3], "pixel {x},{y}: the reference image's value");
        }
    }
    assert!(surfaces > width * height / 2, "most pixels hit a surface ({surfaces})");
}

/// A ground plane lit by one point light and one spot light, seen from straight above.
const CLOSED_FORM: &str = r#"(
    format_version: 1,
    settings: (active_camera: Some("Top"), background: (0.0, 0.0, 0.0), show_light_meshes: false),
    entities: [
        (id: 1, name: "Top", translation: (0.0, 10.0, 0.0), rotation: (-0.7071067811865476, 0.0, 0.0, 0.7071067811865476),
         camera: Some(Orthographic(height: 8.0, near: 0.1, far: 20.0))),
        (id: 2, name: "Ground", scale: (8.0, 1.0, 8.0), mesh: Some(Primitive(shape: Plane)),
         material: Some((ambient: (0.1, 0.2, 0.3), diffuse: (0.6, 0.5, 0.4), specular: (0.3, 0.3, 0.3), shininess: 16.0))),
        (id: 3, name: "Bulb", translation: (0.5, 2.0, -0.25),
         light: Some(Point(color: (0.9, 0.8, 0.7), attenuation: (constant: 1.0, linear: 0.2, quadratic: 0.05)))),
        (id: 4, name: "Beam", translation: (-0.5, 3.0, 0.5), rotation: (-0.7071067811865476, 0.0, 0.0, 0.7071067811865476),
         light: Some(Spot(color: (0.4, 0.6, 0.8), attenuation: (constant: 1.0, linear: 0.0, quadratic: 0.1), cutoff_deg: 40.0, exponent: 3.0))),
    ],
)"#;

#[test]
fn on_a_closed_form_scene_each_term_is_the_formula() {
    let dir = temp_dir("closed-form");
    let scene = dir.join("closed.lantern.ron");
    std::fs::write(&scene, CLOSED_FORM).unwrap();
    let out = lantern().args(["probe", "--size", "80x80", "--pixel", "43,37", "--json"]).arg(&scene).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["entity"], "Ground");
    let v = |value: &serde_json::Value| {
        DVec3::new(value[0].as_f64().unwrap(), value[1].as_f64().unwrap(), value[2].as_f64().unwrap())
    };
    let p = v(&report["surface"]["position"]);
    assert!(p.y.abs() < 1e-9, "the hit lies on the ground: {p}");
    let (n, e) = (DVec3::Y, DVec3::Y);
    let (k_a, k_d, k_s, shininess) = (DVec3::new(0.1, 0.2, 0.3), DVec3::new(0.6, 0.5, 0.4), DVec3::splat(0.3), 16.0);
    let lights = report["lights"].as_array().unwrap();
    assert_eq!(lights.len(), 2);
    let mut total = DVec3::ZERO;
    for (light, (position, color, (kc, kl, kq), spot)) in lights.iter().zip([
        (DVec3::new(0.5, 2.0, -0.25), DVec3::new(0.9, 0.8, 0.7), (1.0, 0.2, 0.05), None),
        (DVec3::new(-0.5, 3.0, 0.5), DVec3::new(0.4, 0.6, 0.8), (1.0, 0.0, 0.1), Some((40.0f64, 3.0))),
    ]) {
        let to_light = position - p;
        let d = to_light.length();
        let l = to_light / d;
        let attenuation = 1.0 / (kc + kl * d + kq * d * d);
        let spot_factor = spot.map_or(1.0, |(cutoff, f): (f64, f64)| {
            let cos = (-l).dot(DVec3::NEG_Y);
            if cos <= cutoff.to_radians().cos() { 0.0 } else { cos.powf(f) }
        });
        assert!(spot_factor > 0.0, "the probed point is inside the spot's cone");
        let c = color * attenuation * spot_factor;
        let n_dot_l = n.dot(l);
        let r = 2.0 * n_dot_l * n - l;
        let expected = [c * k_a, c * k_d * n_dot_l.max(0.0), c * k_s * r.dot(e).max(0.0).powf(shininess)];
        let close = |a: DVec3, b: DVec3| (a - b).abs().max_element() <= 1e-12 * (1.0 + b.abs().max_element());
        for (key, want) in ["ambient", "diffuse", "specular"].into_iter().zip(expected) {
            assert!(
                close(v(&light[key]), want),
                "{}: {key} {} against the formula's {want}",
                light["name"],
                v(&light[key])
            );
        }
        assert!((light["attenuation"].as_f64().unwrap() - attenuation).abs() < 1e-12);
        assert!((light["spot_factor"].as_f64().unwrap() - spot_factor).abs() < 1e-12);
        assert!((light["n_dot_l"].as_f64().unwrap() - n_dot_l).abs() < 1e-12);
        assert!((light["distance"].as_f64().unwrap() - d).abs() < 1e-12);
        total += expected[0] + expected[1] + expected[2];
    }
    let got = v(&report["total"]);
    assert!((got - total).abs().max_element() < 1e-12, "total {got} against {total}");
    let srgb8: Vec<u64> = report["srgb8"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap()).collect();
    assert_eq!(srgb8, [total.x, total.y, total.z].map(|c| u64::from(linear_to_srgb8(c))));
    if report["gpu_srgb8"].is_array() {
        for (g, r) in report["gpu_srgb8"].as_array().unwrap().iter().zip(&srgb8) {
            assert!(g.as_u64().unwrap().abs_diff(*r) <= 1, "the GPU within one step of the reference");
        }
    }
    // A pixel outside the image is refused by name.
    let out = lantern().args(["probe", "--size", "80x80", "--pixel", "80,0"]).arg(&scene).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("outside the 80x80 image"));
}

/// Renders `scene` to linear EXR, lit by `only` (every light when empty); the pixels.
fn render_exr(scene: &std::path::Path, dir: &std::path::Path, only: &[&str], reference: bool) -> Vec<f32> {
    let name = format!("{}{}.exr", if reference { "ref-" } else { "gpu-" }, only.join("+"));
    let out_path = dir.join(name);
    let mut command = lantern();
    command.args(["render", "--size", "64x36", "--hide-light-meshes", "-o"]).arg(&out_path).arg(scene);
    for light in only {
        command.args(["--only-light", light]);
    }
    if reference {
        command.arg("--reference");
    }
    let out = command.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    image::open(&out_path).unwrap().into_rgb32f().into_raw()
}

#[test]
fn solo_renders_add_up_to_the_full_render() {
    let dir = temp_dir("solo");
    // The default scene on a black background (no emission), so a pixel's colour is the sum of
    // the lights' parts and nothing is counted once per light.
    let scene = dir.join("black.lantern.ron");
    let text = lantern::DEFAULT_SCENE_RON.replacen(
        "active_camera: Some(\"Camera\"),",
        "active_camera: Some(\"Camera\"),\n        background: (0.0, 0.0, 0.0),",
        1,
    );
    std::fs::write(&scene, text).unwrap();
    let lights = ["Sun", "Lamp", "Spot"];
    for reference in [true, false] {
        if !reference && common_gpu_missing() {
            continue;
        }
        let full = render_exr(&scene, &dir, &[], reference);
        let solos: Vec<Vec<f32>> = lights.iter().map(|l| render_exr(&scene, &dir, &[l], reference)).collect();
        let mut worst = 0.0f32;
        for (i, &f) in full.iter().enumerate() {
            // The reference adds the lights in their order, so its sum is exact in f64; the EXR
            // holds f32, which rounds each image once.
            let sum = solos.iter().map(|s| f64::from(s[i])).sum::<f64>() as f32;
            let tolerance = if reference { 4.0 * f32::EPSILON * f.abs().max(1e-3) } else { 2e-5 };
            worst = worst.max((sum - f).abs());
            assert!(
                (sum - f).abs() <= tolerance,
                "{} value {i}: solo sum {sum} against {f}",
                if reference { "reference" } else { "GPU" }
            );
        }
        assert!(full.iter().any(|&v| v > 0.1), "the full render is lit");
        eprintln!("{}: worst difference {worst:e}", if reference { "reference" } else { "GPU" });
    }
    // Two lights at once, and a name no light has.
    let pair = render_exr(&scene, &dir, &["Sun", "Spot"], true);
    assert!(pair.iter().zip(render_exr(&scene, &dir, &["Sun"], true)).any(|(a, b)| *a > b), "the spot adds light");
    let out =
        lantern().args(["render", "--only-light", "Moon", "-o"]).arg(dir.join("x.png")).arg(&scene).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no light named \"Moon\""));
}

fn common_gpu_missing() -> bool {
    super::common::gpu().is_none()
}

/// The false-colour views, pixel by pixel against the reference's own terms: the brightest-light
/// view colours a pixel by the light adding most, the exposure view marks clipping and black.
#[test]
fn false_colour_views_mark_the_brightest_light_and_the_exposure() {
    use lantern::probe::{CLIPPED_COLOUR, LIGHT_PALETTE, UNDER_ONE_STEP_COLOUR};
    let dir = temp_dir("false-colour");
    // The default scene with the lamp far too bright, so some of it clips.
    let scene = dir.join("bright.lantern.ron");
    let text = lantern::DEFAULT_SCENE_RON;
    let bright = text.replacen("color: (0.9, 0.65, 0.35)", "color: (9.0, 6.5, 3.5)", 1);
    assert_ne!(bright, text, "the lamp's colour was found");
    std::fs::write(&scene, &bright).unwrap();
    let (width, height) = (48, 27);
    let mut loaded = SceneFile::from_ron_str(&bright, "bright").unwrap().to_scene();
    let view = SceneView::extract(&mut loaded, &ViewOptions::default()).unwrap();
    let tracer = Tracer::new(&view, width, height);
    for (kind, file) in [("brightest", "brightest.png"), ("exposure", "exposure.png")] {
        let out_path = dir.join(file);
        let out = lantern()
            .args(["render", "--false-colour", kind, "--size", "48x27", "-o"])
            .arg(&out_path)
            .arg(&scene)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let legend = String::from_utf8_lossy(&out.stdout).into_owned();
        let image = image::open(&out_path).unwrap().into_rgb8();
        let (mut clipped, mut black, mut by_light) = (0, 0, [0usize; 3]);
        for y in 0..height {
            for x in 0..width {
                let probe = tracer.probe(f64::from(x) + 0.5, f64::from(y) + 0.5);
                let got = image.get_pixel(x, y).0;
                if kind == "exposure" {
                    let c = probe.color();
                    if c.max_element() > 1.0 {
                        assert_eq!(got, CLIPPED_COLOUR, "pixel {x},{y} clips ({c})");
                        clipped += 1;
                    } else if [c.x, c.y, c.z].map(linear_to_srgb8) == [0, 0, 0] {
                        assert_eq!(got, UNDER_ONE_STEP_COLOUR, "pixel {x},{y} is black");
                        black += 1;
                    } else {
                        assert!(got[0] == got[1] && got[1] == got[2], "pixel {x},{y} in range is grey: {got:?}");
                    }
                } else if let Probe::Surface(s) = &probe {
                    let sums: Vec<f64> =
                        s.lights.iter().map(|t| if t.reaches { t.total().element_sum() } else { 0.0 }).collect();
                    let (best, most) =
                        sums.iter().enumerate().fold((0, 0.0), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
                    if most > 0.0 {
                        assert_eq!(got, LIGHT_PALETTE[best], "pixel {x},{y}: light {best} adds most ({sums:?})");
                        by_light[best] += 1;
                    }
                }
            }
        }
        if kind == "exposure" {
            assert!(clipped > 0, "the bright lamp clips somewhere");
            assert!(legend.contains("clips") && legend.contains("8-bit step"), "{legend}");
            let _ = black;
        } else {
            assert!(by_light[0] > 0 && by_light[1] > 0, "the sun and the lamp each win somewhere: {by_light:?}");
            for name in ["Sun", "Lamp"] {
                assert!(legend.contains(name), "the legend names {name}: {legend}");
            }
        }
    }
    let out = lantern()
        .args(["render", "--false-colour", "exposure", "-o"])
        .arg(dir.join("x.exr"))
        .arg(&scene)
        .output()
        .unwrap();
    assert!(!out.status.success(), "a false-colour view is PNG only");
}
