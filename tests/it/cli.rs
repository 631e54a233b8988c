//! The `lantern` binary end to end: render outputs, the no-adapter fallback, clear errors.

use crate::common::lantern;
use std::process::Command;

fn temp_dir(name: &str) -> crate::common::Scratch {
    crate::common::Scratch::new(&format!("cli-{name}"))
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
}

#[test]
fn an_adapter_that_cannot_render_float_targets_is_passed_over_not_a_crash() {
    // Mesa's OpenGL ES adapter (llvmpipe through EGL) cannot render to `Rgba32Float`; wgpu used
    // to panic creating the pipeline. Now such an adapter is refused up front with the reason,
    // and the render falls back; an adapter that can render draws the same image.
    let dir = temp_dir("gl");
    let out = dir.join("gl.png");
    let output = lantern()
        .env("WGPU_BACKEND", "gl")
        .args(["render", "-o", out.to_str().unwrap(), "--size", "128x72"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    if stderr.contains("reference renderer") {
        // The reason is named: the GL adapter's shortfall, or that there is no GL adapter at all.
        assert!(
            stderr.contains("(Gl) cannot render to") || stderr.contains("No suitable graphics adapter found"),
            "{stderr}"
        );
        eprintln!("the GL adapter was passed over: {stderr}");
    }
    let written = image::open(&out).unwrap().into_rgba8();
    let expected = reference_of_default_scene(128, 72).to_srgb8();
    let worst = written
        .pixels()
        .zip(expected.pixels())
        .flat_map(|(a, b)| (0..3).map(move |c| a.0[c].abs_diff(b.0[c])))
        .max()
        .unwrap();
    assert!(worst <= 1, "GL render differs from the reference by {worst} 8-bit steps");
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
}

const MODELS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/models");

#[test]
fn inspect_json_reports_triangles_and_bounds_a_script_can_read() {
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{MODELS}/expected.json")).unwrap()).unwrap();
    for relative in [
        "gltf/Box/glTF/Box.gltf",
        "gltf/SimpleMeshes/glTF-Embedded/SimpleMeshes.gltf",
        "gltf/MultipleScenes/glTF-Embedded/MultipleScenes.gltf",
        "obj/TwoObjects/two_objects.obj",
        "obj/TorusCreasesPixar/catmark_torus_creases0.obj",
    ] {
        let out = lantern().args(["inspect", "--json", &format!("{MODELS}/{relative}")]).output().unwrap();
        assert!(out.status.success(), "{relative}: {}", String::from_utf8_lossy(&out.stderr));
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let want = &expected[relative];
        assert_eq!(report["triangles"], want["triangles"], "{relative}");
        for key in ["min", "max"] {
            for axis in 0..3 {
                let (got, want) =
                    (report["bounds"][key][axis].as_f64().unwrap(), want["aabb"][key][axis].as_f64().unwrap());
                assert!((got - want).abs() <= 1e-4 * want.abs().max(1.0), "{relative} {key}[{axis}]: {got} vs {want}");
            }
        }
        assert!(report["entities"][0]["model"]["path"].is_string(), "{relative}: the root names its model");
    }
}

#[test]
fn invalid_models_exit_non_zero_with_the_message_on_stderr() {
    for relative in [
        "obj/Invalid_TobjIndexOutOfRange/invalid_index.obj",
        "gltf/Invalid_IndexOutOfRange/AllIndicesOutOfRange.gltf",
        "gltf/Invalid_MissingBin/BoxTextured.gltf",
    ] {
        for command in ["inspect", "render", "import"] {
            let dir = temp_dir("invalid");
            let out = lantern().current_dir(&dir).args([command, &format!("{MODELS}/{relative}")]).output().unwrap();
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(!out.status.success(), "{command} {relative} must fail");
            let name = std::path::Path::new(relative).file_name().unwrap().to_string_lossy().into_owned();
            assert!(stderr.contains(&name) && !stderr.contains("panicked"), "{command} {relative}: {stderr}");
            assert!(out.stdout.is_empty() || !String::from_utf8_lossy(&out.stdout).contains("wrote"));
        }
    }
}

#[test]
fn import_writes_a_scene_that_renders_like_the_model_itself() {
    let dir = temp_dir("import");
    let model = format!("{MODELS}/gltf/BoxTextured/glTF-Binary/BoxTextured.glb");
    let scene = dir.join("box.lantern.ron");
    let out = lantern().args(["import", &model, "-o"]).arg(&scene).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The scene is in a temporary folder and the model in the repository: outside its folder.
    assert!(String::from_utf8_lossy(&out.stderr).contains("--allow-outside-paths"));
    let text = std::fs::read_to_string(&scene).unwrap();
    assert!(text.contains("BoxTextured.glb") && text.contains("Camera") && text.contains("Directional"), "{text}");

    let (from_scene, from_model) = (dir.join("scene.exr"), dir.join("model.exr"));
    for (input, output) in [(scene.to_string_lossy().into_owned(), &from_scene), (model.clone(), &from_model)] {
        let out = lantern()
            .args(["render", &input, "--allow-outside-paths", "--size", "160x120", "-o"])
            .arg(output)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let a = image::open(&from_scene).unwrap().to_rgba32f();
    let b = image::open(&from_model).unwrap().to_rgba32f();
    assert_eq!(a.as_raw(), b.as_raw(), "a model renders the same directly and through its scene");
    // The box fills the middle of the frame: the centre is not background.
    let centre = a.get_pixel(80, 60).0;
    assert!(centre[0] + centre[1] + centre[2] > 0.2, "{centre:?}");
}

#[test]
fn import_never_overwrites_unasked_nor_writes_over_its_model_nor_a_non_scene_file() {
    let dir = temp_dir("import-overwrite");
    let model = dir.join("tri.obj");
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::fs::write(&model, obj).unwrap();
    let import = |extra: &[&str]| lantern().arg("import").arg(&model).args(extra).output().unwrap();

    // The default output is written once; a second import refuses to replace it.
    assert!(import(&[]).status.success());
    let scene = dir.join("tri.lantern.ron");
    let first = std::fs::read(&scene).unwrap();
    std::fs::write(&scene, b"// the user's edits").unwrap();
    let again = import(&[]);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(!again.status.success() && stderr.contains("already exists") && stderr.contains("--force"), "{stderr}");
    assert_eq!(std::fs::read(&scene).unwrap(), b"// the user's edits");
    // --force replaces it.
    assert!(import(&["--force"]).status.success());
    assert_eq!(std::fs::read(&scene).unwrap(), first);

    // Never over the model itself, not even with --force or through a link.
    let link = dir.join("link.lantern.ron");
    #[cfg(unix)]
    std::os::unix::fs::symlink(&model, &link).unwrap();
    for output in [model.to_str().unwrap(), link.to_str().unwrap()] {
        if !std::path::Path::new(output).exists() {
            continue;
        }
        let out = import(&["--force", "-o", output]);
        assert!(!out.status.success(), "{output}");
        assert_eq!(std::fs::read_to_string(&model).unwrap(), obj, "{output}");
    }
    // A non-scene output is refused before any work: nothing is written.
    let png = dir.join("box.png");
    let out = import(&["-o", png.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && stderr.contains(".lantern.ron"), "{stderr}");
    assert!(!png.exists());
}

#[test]
fn without_a_display_the_editor_says_so_and_points_to_render() {
    for args in [&[][..], &["edit"][..], &["assets/scenes/default.lantern.ron"][..]] {
        let output = lantern().env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY").args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{args:?}: {stderr}");
        assert!(stderr.contains("no display") && stderr.contains("lantern render"), "{args:?}: {stderr}");
    }
}

#[test]
fn the_editor_refuses_a_missing_file_by_name() {
    let output = lantern().env("DISPLAY", ":12345").arg("no/such/scene.lantern.ron").output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(stderr.contains("no/such/scene.lantern.ron"), "{stderr}");
}

/// Long commands draw a bar on stderr only when it is a terminal: piped, they print nothing
/// extra; under a pseudo-terminal (`script`), the import's stages and the reference's rows show.
#[test]
fn progress_bars_are_drawn_only_on_a_terminal() {
    let dir = temp_dir("progress");
    // The model beside the scene, so the import has nothing to warn of.
    let model = dir.join("teapot.obj").display().to_string();
    std::fs::copy(format!("{MODELS}/obj/Teapot/teapot.obj"), &model).unwrap();
    let output = dir.join("teapot.lantern.ron");
    let piped = lantern().args(["import", &model, "-o"]).arg(&output).output().unwrap();
    assert!(piped.status.success(), "{}", String::from_utf8_lossy(&piped.stderr));
    assert_eq!(String::from_utf8_lossy(&piped.stderr), "", "nothing extra on a pipe");
    let image = dir.join("teapot.png");
    let piped =
        lantern().args(["render", &model, "--reference", "--size", "64x48", "-o"]).arg(&image).output().unwrap();
    assert!(piped.status.success(), "{}", String::from_utf8_lossy(&piped.stderr));
    assert_eq!(String::from_utf8_lossy(&piped.stderr), "");

    if Command::new("script").arg("--version").output().is_err() {
        eprintln!("SKIPPED: `script` (util-linux) is not installed, so no pseudo-terminal can be made");
        return;
    }
    let command =
        format!("{} render {model} --reference --size 64x48 -o {}", env!("CARGO_BIN_EXE_lantern"), image.display());
    let transcript = dir.join("transcript.txt");
    let on_terminal = Command::new("script")
        .args(["-q", "-e", "-c", &command])
        .arg(&transcript)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    assert!(on_terminal.status.success(), "{}", String::from_utf8_lossy(&on_terminal.stderr));
    let drawn = std::fs::read_to_string(&transcript).unwrap();
    for expected in ["parsing", "building meshes", "reference", "100%"] {
        assert!(drawn.contains(expected), "{expected:?} missing from the terminal's output:\n{drawn}");
    }
}
