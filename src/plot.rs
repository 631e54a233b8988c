//! The run-time-against-error plot of `lantern bench` (plotters, drawn into memory and saved as
//! PNG through `image`, so no system font or library is needed).

use std::path::Path;

use plotters::prelude::*;

use crate::bench::QualityPoint;

const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Draws mean error (8-bit steps) against GPU frame time for every quality setting, one
/// colour per scene, on log axes, the Pareto front joined by a line and labelled, and the
/// default setting ringed.
pub fn pareto(path: &Path, points: &[QualityPoint]) -> anyhow::Result<()> {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    let (width, height) = (900u32, 560u32);
    let mut pixels = vec![0u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let max_time = points.iter().map(|p| p.gpu_frame.as_secs_f64() * 1e3).fold(0.1, f64::max) * 1.3;
        let min_time = points.iter().map(|p| p.gpu_frame.as_secs_f64() * 1e3).fold(max_time, f64::min) / 1.3;
        let max_error = points.iter().map(|p| p.mean_error).fold(0.01, f64::max) * 2.0;
        let min_error = points.iter().map(|p| p.mean_error).filter(|e| *e > 0.0).fold(max_error, f64::min) / 2.0;
        let mut chart = ChartBuilder::on(&root)
            .caption("Lantern quality settings: run time against error", ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d((min_time..max_time).log_scale(), (min_error..max_error).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("GPU frame time (ms, 320x180, llvmpipe, log)")
            .y_desc("mean error against the f64 reference (8-bit steps, log)")
            .label_style(("sans-serif", 14))
            .draw()?;
        for (scene, color) in [("default", BLUE), ("64 lights", RED)] {
            let mine: Vec<&QualityPoint> = points.iter().filter(|p| p.scene == scene).collect();
            let xy = |p: &QualityPoint| (p.gpu_frame.as_secs_f64() * 1e3, p.mean_error.max(min_error));
            chart
                .draw_series(mine.iter().map(|p| Circle::new(xy(p), 5, color.filled())))?
                .label(format!("{scene} scene"))
                .legend(move |(x, y)| Circle::new((x, y), 5, color.filled()));
            let mut front: Vec<(f64, f64)> = mine.iter().filter(|p| p.pareto).map(|p| xy(p)).collect();
            front.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart.draw_series(LineSeries::new(front, color.stroke_width(2)))?;
            chart.draw_series(
                mine.iter().filter(|p| p.is_default).map(|p| Circle::new(xy(p), 10, color.stroke_width(2))),
            )?;
            // Labels on the front and the default only; the table has them all.
            chart.draw_series(mine.iter().filter(|p| p.pareto || p.is_default).map(|p| {
                Text::new(p.setting.split(" (").next().unwrap_or("").to_owned(), (xy(p).0, xy(p).1), ("sans-serif", 13))
            }))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
        root.present()?;
    }
    let image = image::RgbImage::from_raw(width, height, pixels).ok_or_else(|| anyhow::anyhow!("plot buffer size"))?;
    let mut bytes = Vec::new();
    image.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    crate::atomic_write::write_atomic(path, &bytes)?;
    Ok(())
}
