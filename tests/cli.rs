//! The `lantern` binary end to end: render outputs, the no-adapter fallback, clear errors.

#![allow(clippy::unwrap_used, reason = "a test fails loudly by unwrapping, helpers included")]

use std::path::PathBuf;
use std::process::Command;

fn lantern() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_lantern"));
    command.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    command
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lantern-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn reference_of_default_scene(width: u32, height: u32) -> lantern::image_io::LinearImage {
    let mut scene = lantern::cli::load_scene(None).unwrap();
    let view = lantern::cli::scene_view(&mut scene, &lantern::scene::view::ViewOptions::default()).unwrap();
    lantern::reference::render(&view, width, height).to_linear_image()
}

#[test]
fn without_an_adapter_render_falls_back_to_the_reference_image() {
    let dir = temp_dir("fallback");
    let out = dir.join("fallback.exr");
    // wgpu has no Metal backend on Linux: asking for only that leaves no adapter at all.
    let output = lantern()
        .env("WGPU_BACKEND", "metal")
        .args(["render", "-o", out.to_str().unwrap(), "--size", "128x72"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.contains("no GPU adapter") && stderr.contains("reference renderer"), "{stderr}");
    let written = image::open(&out).unwrap().into_rgba32f();
    let expected = reference_of_default_scene(128, 72);
    assert_eq!((written.width(), written.height()), (128, 72));
    let written: Vec<[f32; 4]> = written.pixels().map(|p| p.0).collect();
    assert_eq!(written, expected.pixels, "the fallback image is the reference image, bit for bit");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn render_writes_srgb_png_and_hides_light_meshes_on_request() {
    let dir = temp_dir("png");
    let with = dir.join("with.png");
    let without = dir.join("without.png");
    for (path, extra) in [(&with, None), (&without, Some("--hide-light-meshes"))] {
        let mut command = lantern();
        command.args(["render", "--reference", "-o", path.to_str().unwrap(), "--size", "160x90"]);
        command.args(extra);
        let output = command.output().unwrap();
        assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    }
    let with = image::open(&with).unwrap().into_rgba8();
    let without = image::open(&without).unwrap().into_rgba8();
    let expected = reference_of_default_scene(160, 90).to_srgb8();
    assert_eq!(with, expected);
    let differing = with.pixels().zip(without.pixels()).filter(|(a, b)| a != b).count();
    assert!(differing > 10, "hiding the light meshes changed only {differing} pixels");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_exits_non_zero_with_a_clear_message() {
    let dir = temp_dir("bad");
    let scene = dir.join("broken.lantern.ron");
    std::fs::write(&scene, "(format_version: 1,\n entities: [(id: 1, scale: (1.0, NaN, 1.0))])").unwrap();
    let cases: [(Vec<&str>, &str); 4] = [
        (vec!["render", scene.to_str().unwrap()], "broken.lantern.ron:2:"),
        (vec!["render", "/nonexistent/none.lantern.ron"], "/nonexistent/none.lantern.ron"),
        (vec!["render", "--size", "12by7"], "expected WIDTHxHEIGHT"),
        (vec!["render", "--camera", "Nobody", "--reference"], "no camera named \"Nobody\""),
    ];
    for (args, expected) in cases {
        let output = lantern().current_dir(&dir).args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(expected), "{args:?}: {stderr:?} lacks {expected:?}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn accuracy_prints_every_figure_and_writes_a_heatmap() {
    if lantern::render::headless::HeadlessRenderer::new().is_err() && std::env::var_os("CI").is_none() {
        eprintln!("\n!!! SKIPPING GPU TEST: no GPU adapter on this machine; under CI this is a failure.\n");
        return;
    }
    let dir = temp_dir("accuracy");
    let heatmap = dir.join("heat.png");
    let output =
        lantern().args(["accuracy", "--size", "128x72", "--heatmap", heatmap.to_str().unwrap()]).output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{}", String::from_utf8_lossy(&output.stderr));
    for figure in [
        "GPU (",
        "reference (f64",
        "max error: ",
        "99.9th percentile error: ",
        "mean error: ",
        "PSNR: ",
        "NaN/Inf pixels: 0",
        "pixels compared: 9216",
        "interior within 1 step: ",
    ] {
        assert!(stdout.contains(figure), "{stdout:?} lacks {figure:?}");
    }
    assert_eq!(image::open(&heatmap).unwrap().width(), 128);
    std::fs::remove_dir_all(&dir).unwrap();
}
