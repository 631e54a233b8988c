//! End to end: the real `lantern` binary in a real window under X (Xvfb in CI), driven with
//! `xdotool` and looked at with `ImageMagick`'s `import`. Screenshot (the default scene with its
//! light meshes), click the cube (selected), drag the gizmo's Y arrow (moved), Ctrl+S (the file
//! has it), Ctrl+Z and Ctrl+S (the file is back to the start). State is checked through the
//! saved file; pixels only loosely. Screenshots go to `tests/artifacts/editor-e2e-*.png`.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use image::RgbImage;
use lantern::scene::SceneFile;

/// Whether the tools and a display are there; under CI their absence is a failure.
fn have_display() -> bool {
    let tools = ["xdotool", "import"].iter().all(|tool| {
        Command::new("sh")
            .arg("-c")
            .arg(format!("command -v {tool}"))
            .stdout(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    });
    let ok = tools && std::env::var_os("DISPLAY").is_some();
    if !ok {
        assert!(std::env::var_os("CI").is_none(), "CI must provide a display (Xvfb), xdotool and ImageMagick");
        eprintln!("\n!!! SKIPPING WINDOW TEST: no DISPLAY, xdotool or ImageMagick `import` on this machine.\n");
        return false;
    }
    // A DISPLAY that names no running server is a broken machine, not a missing display.
    let answers = Command::new("xdotool").arg("getdisplaygeometry").output().unwrap();
    assert!(
        answers.status.success(),
        "DISPLAY={} does not answer: {}",
        std::env::var("DISPLAY").unwrap_or_default(),
        String::from_utf8_lossy(&answers.stderr).trim()
    );
    true
}

/// One window test at a time: they share the display, its focus and its pointer.
static DISPLAY_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn xdotool(args: &[&str]) -> String {
    let out = Command::new("xdotool").args(args).output().unwrap();
    String::from_utf8_lossy(&out.stdout).trim().to_owned()
}

/// Kills the editor when the test ends, however it ends.
struct Editor {
    child: Child,
    /// Where the editor's stderr goes, for a failure to quote.
    stderr_path: PathBuf,
}

impl Editor {
    /// What a failure says of the editor: whether it is still running, and the end of its stderr.
    fn describe(&mut self) -> String {
        let state = match self.child.try_wait() {
            Ok(Some(status)) => format!("the editor exited ({status})"),
            Ok(None) => "the editor is still running".to_owned(),
            Err(e) => format!("the editor's state is unknown ({e})"),
        };
        let stderr = std::fs::read_to_string(&self.stderr_path).unwrap_or_default();
        let tail: Vec<&str> = stderr.lines().rev().take(30).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        let windows = xdotool(&["search", "--name", "."]).lines().count();
        format!("{state}; {windows} windows on the display; its stderr ends:\n{}", tail.join("\n"))
    }
}

impl Drop for Editor {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn artifacts() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/artifacts");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The window's pixels (a screenshot of the whole screen, cropped to the window).
fn screenshot(name: &str, window: (i32, i32, u32, u32)) -> RgbImage {
    let path = artifacts().join(format!("editor-e2e-{name}.png"));
    let status = Command::new("import").args(["-window", "root"]).arg(&path).status().unwrap();
    assert!(status.success(), "import failed");
    let full = image::open(&path).unwrap().to_rgb8();
    let (x, y, w, h) = window;
    let cropped =
        image::imageops::crop_imm(&full, x.max(0) as u32, y.max(0) as u32, w.min(full.width()), h.min(full.height()))
            .to_image();
    cropped.save(&path).unwrap();
    cropped
}

/// Pixels that satisfy `test`, and their centre.
fn find(image: &RgbImage, test: impl Fn([u8; 3]) -> bool) -> (usize, Option<(f64, f64)>) {
    let (mut n, mut sx, mut sy) = (0usize, 0.0, 0.0);
    for (x, y, p) in image.enumerate_pixels() {
        if test(p.0) {
            n += 1;
            sx += f64::from(x);
            sy += f64::from(y);
        }
    }
    (n, (n > 0).then(|| (sx / n as f64, sy / n as f64)))
}

fn near(p: [u8; 3], want: [u8; 3], tolerance: i32) -> bool {
    p.iter().zip(want).all(|(a, b)| (i32::from(*a) - i32::from(b)).abs() <= tolerance)
}

/// The cube's red (lit `k_d` = (0.75, 0.15, 0.12); about sRGB (223, 108, 98) in front).
fn is_cube_colour(p: [u8; 3]) -> bool {
    p[0] > 150 && i32::from(p[0]) - i32::from(p[1]) > 70 && i32::from(p[0]) - i32::from(p[2]) > 70
}

/// Pixels of a solid red area (the thin red X axis line is not one).
fn cube_pixels(image: &RgbImage) -> (usize, Option<(f64, f64)>) {
    let solid = |x: u32, y: u32| {
        [(0, 0), (3, 0), (0, 3)].iter().all(|(dx, dy)| {
            image.get_pixel_checked(x + dx, y + dy).is_some_and(|p| is_cube_colour(p.0))
                && x >= 3
                && y >= 3
                && is_cube_colour(image.get_pixel(x - 3, y - 3).0)
        })
    };
    let (mut n, mut sx, mut sy) = (0usize, 0.0, 0.0);
    for (x, y, _) in image.enumerate_pixels() {
        if solid(x, y) {
            n += 1;
            sx += f64::from(x);
            sy += f64::from(y);
        }
    }
    (n, (n > 0).then(|| (sx / n as f64, sy / n as f64)))
}

/// The selection box of the active entity: linear (1, 0.35, 0), sRGB (255, 160, 0).
fn is_highlight(p: [u8; 3]) -> bool {
    near(p, [255, 160, 0], 25)
}

/// The point light's mesh, unlit in its colour: linear (0.9, 0.65, 0.35), sRGB (243, 211, 160).
fn is_lamp(p: [u8; 3]) -> bool {
    near(p, [243, 211, 160], 28)
}

/// The gizmo's Y arrow: (0, 255, 125) blended over the scene.
fn is_gizmo_y(p: [u8; 3]) -> bool {
    p[1] > 150 && p[0] < 90 && p[2] > 50 && p[2] < 190
}

fn cube_y(path: &Path) -> f64 {
    let file = SceneFile::load(path).unwrap();
    let cube = file.entities.iter().find(|e| e.name == "Cube").unwrap();
    cube.translation.1.0
}

/// Starts the editor on `scene` with settings in `config`, waits for its window and focuses it;
/// returns the process (killed when dropped), the window id and its rectangle on screen.
fn start_editor(scene: &Path, config: &Path) -> (Editor, String, (i32, i32, u32, u32)) {
    let stderr_path = scene.with_extension("editor-stderr.txt");
    let spawn = || Editor {
        child: Command::new(env!("CARGO_BIN_EXE_lantern"))
            .arg(scene)
            .env("LANTERN_CONFIG_DIR", config)
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&stderr_path).unwrap())
            .spawn()
            .unwrap(),
        stderr_path: stderr_path.clone(),
    };
    let title = format!("{} - Lantern", scene.file_name().unwrap().to_string_lossy());
    // An X server resets when its last client leaves, and refuses a client that connects during
    // the reset: between two editors (one killed, the next started) this one can be refused.
    // `.ci/run` starts Xvfb with -noreset; on a display started without it, a refused connection,
    // and only that, is tried again, loudly.
    let mut editor = spawn();
    for attempt in 1..=3 {
        let start = Instant::now();
        let refused = loop {
            if !xdotool(&["search", "--name", &title]).is_empty() || start.elapsed() > Duration::from_secs(10) {
                break false;
            }
            if matches!(editor.child.try_wait(), Ok(Some(_))) {
                let stderr = std::fs::read_to_string(&stderr_path).unwrap_or_default();
                break stderr.contains("could not connect to the display");
            }
            std::thread::sleep(Duration::from_millis(100));
        };
        if !refused || attempt == 3 {
            break;
        }
        // Past the test harness's capture (which `eprintln!` goes to), so a passing run shows it.
        let _ = writeln!(
            std::io::stderr(),
            "\n!!! the display refused the editor's connection (attempt {attempt}); starting it again\n"
        );
        std::thread::sleep(Duration::from_secs(1));
        editor = spawn();
    }
    let mut window = String::new();
    wait_for(&mut editor, &format!("a window titled {title:?}"), Duration::from_mins(5), || {
        xdotool(&["search", "--name", &title]).lines().next().unwrap_or("").clone_into(&mut window);
        !window.is_empty()
    });
    xdotool(&["windowfocus", "--sync", &window]);
    let geometry = xdotool(&["getwindowgeometry", "--shell", &window]);
    let value = |key: &str| -> i64 {
        geometry.lines().find_map(|l| l.strip_prefix(&format!("{key}="))).unwrap().parse().unwrap()
    };
    let rect = (value("X") as i32, value("Y") as i32, value("WIDTH") as u32, value("HEIGHT") as u32);
    (editor, window, rect)
}

/// Polls `check` until it holds; fails after `timeout`, or as soon as the editor exits, with
/// what the editor printed. The limits are for liveness, not speed: with the whole suite on CI's
/// two cores (and lavapipe's threads beside it), the editor's window once took more than a
/// minute to appear.
fn wait_for(editor: &mut Editor, what: &str, timeout: Duration, mut check: impl FnMut() -> bool) {
    let start = Instant::now();
    while !check() {
        let exited = matches!(editor.child.try_wait(), Ok(Some(_)));
        assert!(
            !exited && start.elapsed() < timeout,
            "gave up waiting for {what} after {:.0} s: {}",
            start.elapsed().as_secs_f64(),
            editor.describe()
        );
        std::thread::sleep(Duration::from_millis(250));
    }
}

#[test]
fn click_drag_undo_and_save_in_the_real_window() {
    if !have_display() {
        return;
    }
    let _display = DISPLAY_LOCK.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = crate::common::Scratch::new("e2e");
    let scene = dir.join("e2e.lantern.ron");
    std::fs::write(&scene, lantern::DEFAULT_SCENE_RON).unwrap();
    let start_y = cube_y(&scene);

    let (mut editor, window, rect) = start_editor(&scene, &dir.join("config"));
    let to_screen = |(x, y): (f64, f64)| (rect.0 + x.round() as i32, rect.1 + y.round() as i32);

    // The default scene, with its light meshes.
    let mut shot = RgbImage::new(1, 1);
    wait_for(&mut editor, "the viewport's first frame", Duration::from_mins(5), || {
        shot = screenshot("1-start", rect);
        cube_pixels(&shot).0 > 500
    });
    let (lamp_pixels, _) = find(&shot, is_lamp);
    assert!(lamp_pixels > 20, "the point light's mesh is drawn ({lamp_pixels} pixels)");
    assert_eq!(find(&shot, is_highlight).0, 0, "nothing is selected yet");
    let (_, cube_centre) = cube_pixels(&shot);
    let cube_centre = cube_centre.unwrap();

    // Click the cube: it is selected (its box and the gizmo appear).
    let (x, y) = to_screen(cube_centre);
    xdotool(&["mousemove", &x.to_string(), &y.to_string(), "click", "1"]);
    wait_for(&mut editor, "the selection highlight", Duration::from_secs(30), || {
        shot = screenshot("2-selected", rect);
        find(&shot, is_highlight).0 > 50 && find(&shot, is_gizmo_y).0 > 20
    });

    let (_, selected_centre) = cube_pixels(&shot);
    let selected_centre = selected_centre.unwrap();
    // Drag the gizmo's Y arrow up: the cube moves up.
    let (_, arrow) = find(&shot, is_gizmo_y);
    let (ax, ay) = to_screen(arrow.unwrap());
    xdotool(&["mousemove", &ax.to_string(), &ay.to_string()]);
    std::thread::sleep(Duration::from_millis(400));
    xdotool(&["mousedown", "1"]);
    for step in 1..=8 {
        std::thread::sleep(Duration::from_millis(120));
        xdotool(&["mousemove", &ax.to_string(), &(ay - step * 10).to_string()]);
    }
    std::thread::sleep(Duration::from_millis(400));
    xdotool(&["mouseup", "1"]);
    std::thread::sleep(Duration::from_millis(600));
    let moved_shot = screenshot("3-moved", rect);
    let (_, moved_centre) = cube_pixels(&moved_shot);
    assert!(moved_centre.unwrap().1 < cube_centre.1 - 10.0, "the cube moved up on screen");

    xdotool(&["windowfocus", "--sync", &window]);
    xdotool(&["key", "ctrl+s"]);
    wait_for(&mut editor, "the save after the drag", Duration::from_secs(30), || cube_y(&scene) > start_y + 0.1);
    let moved_y = cube_y(&scene);

    // Undo, save: the file is back where it started.
    xdotool(&["key", "ctrl+z"]);
    std::thread::sleep(Duration::from_millis(500));
    xdotool(&["key", "ctrl+s"]);
    wait_for(&mut editor, "the save after undo", Duration::from_secs(30), || cube_y(&scene) == start_y);
    let back = screenshot("4-undone", rect);
    let (_, back_centre) = cube_pixels(&back);
    // Still selected, so compared with the selected picture (the gizmo covers part of it).
    assert!((back_centre.unwrap().1 - selected_centre.1).abs() < 3.0, "the cube is back on screen");
    assert!(find(&back, is_highlight).0 > 50, "undo keeps the selection the drag began with");
    assert_eq!(
        std::fs::read_to_string(&scene).unwrap(),
        lantern::DEFAULT_SCENE_RON,
        "undo restores the file byte for byte"
    );
    eprintln!("cube y: {start_y} -> {moved_y} -> {}", cube_y(&scene));
}

/// A flat grid of `n` by `n` quads as an OBJ file (2 n^2 triangles once triangulated).
fn write_grid_obj(path: &Path, n: usize) {
    use std::io::Write as _;
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    for z in 0..=n {
        for x in 0..=n {
            writeln!(out, "v {} 0 {}", x as f64 / n as f64 - 0.5, z as f64 / n as f64 - 0.5).unwrap();
        }
    }
    for z in 0..n {
        for x in 0..n {
            let i = z * (n + 1) + x + 1;
            writeln!(out, "f {} {} {} {}", i, i + n + 1, i + n + 2, i + 1).unwrap();
        }
    }
}

/// Pixels that differ between two screenshots inside `area` (x, y, w, h).
fn changed_pixels(a: &RgbImage, b: &RgbImage, area: (u32, u32, u32, u32)) -> usize {
    let (x0, y0, w, h) = area;
    let mut n = 0;
    for y in y0..(y0 + h).min(a.height()).min(b.height()) {
        for x in x0..(x0 + w).min(a.width()).min(b.width()) {
            if !near(a.get_pixel(x, y).0, b.get_pixel(x, y).0, 12) {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn a_model_imports_while_the_window_keeps_answering() {
    if !have_display() {
        return;
    }
    let _display = DISPLAY_LOCK.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = crate::common::Scratch::new("e2e-import");
    std::fs::create_dir_all(dir.join("config")).unwrap();
    let scene = dir.join("import.lantern.ron");
    std::fs::write(&scene, lantern::DEFAULT_SCENE_RON).unwrap();
    // A model big enough that its import is still running when the menu is clicked (FlightHelmet
    // imports in about 0.2 s here): a grid of 1.1 million triangles, written for the test.
    let models = dir.join("models");
    std::fs::create_dir_all(&models).unwrap();
    write_grid_obj(&models.join("big-grid.obj"), 750);
    // The Import dialog opens where this user last imported from: that folder.
    let settings =
        format!("(layout: \"default\", recent: [], last_import_dir: Some({:?}))", models.display().to_string());
    std::fs::write(dir.join("config/editor.ron"), settings).unwrap();

    let (mut editor, window, rect) = start_editor(&scene, &dir.join("config"));
    let mut idle = RgbImage::new(1, 1);
    wait_for(&mut editor, "the viewport's first frame", Duration::from_mins(5), || {
        idle = screenshot("import-1-start", rect);
        cube_pixels(&idle).0 > 500
    });

    // Ctrl+I, the only model in the folder, Enter: the import starts on the worker.
    xdotool(&["key", "--delay", "150", "ctrl+i"]);
    std::thread::sleep(Duration::from_millis(800));
    screenshot("import-2-dialog", rect);
    xdotool(&["key", "--delay", "150", "Down", "Return"]);
    let started = Instant::now();
    // While it runs, the File menu opens.
    let (fx, fy) = (rect.0 + 20, rect.1 + 12);
    xdotool(&["mousemove", &fx.to_string(), &fy.to_string()]);
    std::thread::sleep(Duration::from_millis(80));
    xdotool(&["click", "1"]);
    // Polled, not slept on: with the whole suite beside it, a frame can take much longer than
    // the 200 ms this once waited.
    let menu_area = (0, 20, 220, 200);
    let mut during = RgbImage::new(1, 1);
    wait_for(&mut editor, "the File menu, opened while the model imports", Duration::from_secs(30), || {
        during = screenshot("import-3-menu-during-import", rect);
        changed_pixels(&idle, &during, menu_area) > 2000
    });
    let progress_area = (rect.2 / 2 - 200, rect.3 - 200, 400, 170);
    let importing = changed_pixels(&idle, &during, progress_area) > 1500;
    let after = started.elapsed().as_secs_f64();
    assert!(importing, "the import's progress is shown beside the open menu ({after:.2} s after Enter)");
    xdotool(&["key", "Escape"]);

    // The model appears, selected (its box) and framed, and it is one step: Ctrl+S has it,
    // Ctrl+Z and Ctrl+S do not.
    let has_model = |path: &Path| std::fs::read_to_string(path).unwrap().contains("big-grid.obj");
    let mut done = RgbImage::new(1, 1);
    xdotool(&["windowfocus", "--sync", &window]);
    wait_for(&mut editor, "the imported model, saved", Duration::from_mins(2), || {
        xdotool(&["key", "ctrl+s"]);
        std::thread::sleep(Duration::from_millis(300));
        has_model(&scene)
    });
    wait_for(&mut editor, "the imported model on screen", Duration::from_secs(30), || {
        done = screenshot("import-4-imported", rect);
        // Selected (the gizmo is on it) and framed, and the outliner has its row.
        find(&done, is_gizmo_y).0 > 20 && changed_pixels(&idle, &done, (rect.2 - 330, 240, 320, 30)) > 100
    });
    xdotool(&["key", "ctrl+z"]);
    std::thread::sleep(Duration::from_millis(400));
    xdotool(&["key", "ctrl+s"]);
    wait_for(&mut editor, "the save after undoing the import", Duration::from_secs(30), || !has_model(&scene));
    assert_eq!(std::fs::read_to_string(&scene).unwrap(), lantern::DEFAULT_SCENE_RON, "one undo takes the import back");
    screenshot("import-5-undone", rect);
}
