//! Progress bars on stderr for the long commands (import, reference renders, `accuracy`,
//! `bench`), drawn by `indicatif` only when stderr is a terminal: piped or redirected output
//! gets nothing extra.

use std::io::IsTerminal as _;
use std::path::Path;

use indicatif::{ProgressBar, ProgressStyle};

use crate::import::Progress;

/// Whether bars are drawn: stderr is a terminal.
pub fn drawn() -> bool {
    std::io::stderr().is_terminal()
}

/// A bar of `total` steps labelled `what`, hidden where stderr is not a terminal.
pub fn bar(total: u64, what: &str) -> ProgressBar {
    if !drawn() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    let style = ProgressStyle::with_template("{msg:>22} [{bar:32}] {percent:>3}% {elapsed_precise}")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_message(what.to_owned());
    bar
}

/// A counter of steps whose total is not known ahead, labelled by the step running.
pub fn spinner(what: &str) -> ProgressBar {
    if !drawn() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new_spinner();
    let style = ProgressStyle::with_template("{spinner} {prefix}: step {pos} {msg} ({elapsed})")
        .unwrap_or_else(|_| ProgressStyle::default_spinner());
    bar.set_style(style);
    bar.set_prefix(what.to_owned());
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    bar
}

/// Import progress that moves a bar named after the model's file, and the bar (finish it).
pub fn import(path: &Path) -> (Progress, ProgressBar) {
    let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
    let bar = bar(1000, &name);
    let listener = bar.clone();
    let progress = Progress::with_listener(move |stage, fraction| {
        listener.set_position((f64::from(fraction) * 1000.0) as u64);
        listener.set_message(stage);
    });
    (progress, bar)
}

/// A bar for the models a scene file loads, named after the one being imported, and the bar
/// (finish it). Nothing is drawn for a scene without models.
pub fn scene_models() -> (crate::scene::model::ImportListener, ProgressBar) {
    let bar = if drawn() { bar(1000, "models") } else { ProgressBar::hidden() };
    bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    let listener = bar.clone();
    let shown = std::sync::atomic::AtomicBool::new(false);
    let listener: crate::scene::model::ImportListener = std::sync::Arc::new(move |path, stage, fraction| {
        if drawn() && !shown.swap(true, std::sync::atomic::Ordering::Relaxed) {
            listener.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
        let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
        listener.set_message(format!("{name}: {stage}"));
        listener.set_position((f64::from(fraction) * 1000.0) as u64);
    });
    (listener, bar)
}

/// Renders `view` with the reference renderer, a bar counting its rows.
pub fn reference_render(
    view: &crate::scene::view::SceneView,
    width: u32,
    height: u32,
) -> crate::reference::ReferenceImage {
    let tracer = crate::reference::Tracer::new(view, width, height);
    reference_render_with(&tracer, height)
}

/// [`Tracer::render`](crate::reference::Tracer::render) with a bar counting its `height` rows.
pub fn reference_render_with(tracer: &crate::reference::Tracer<'_>, height: u32) -> crate::reference::ReferenceImage {
    let bar = bar(u64::from(height), "reference");
    let image = tracer.render_with_progress(&|rows| bar.set_position(u64::from(rows)));
    bar.finish_and_clear();
    image
}
