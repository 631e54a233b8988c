//! Images as renderers produce them (linear float RGBA) and their files: 8-bit sRGB PNG and
//! linear float `OpenEXR`, both written atomically.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use crate::shading::linear_to_srgb8;

/// A linear-light RGBA image, row-major from the top-left, values unclamped.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 4]>,
}

/// Why an image could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{path}: unsupported image type; expected a name ending in .png or .exr")]
    UnknownExtension { path: PathBuf },
    #[error("{path}: cannot encode the image: {source}")]
    Encode { path: PathBuf, source: image::ImageError },
    #[error("{path}: cannot write the image: {source}")]
    Write { path: PathBuf, source: std::io::Error },
}

impl LinearImage {
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 4] {
        self.pixels[(y * self.width + x) as usize]
    }

    /// 8-bit sRGB, clamped to [0, 1] first (see `docs/lighting.md`).
    pub fn to_srgb8(&self) -> image::RgbaImage {
        image::RgbaImage::from_fn(self.width, self.height, |x, y| {
            let [r, g, b, a] = self.pixel(x, y);
            let alpha = (f64::from(a).clamp(0.0, 1.0) * 255.0).round() as u8;
            image::Rgba([
                linear_to_srgb8(f64::from(r)),
                linear_to_srgb8(f64::from(g)),
                linear_to_srgb8(f64::from(b)),
                alpha,
            ])
        })
    }

    /// Count of pixels with a NaN or infinite channel.
    pub fn non_finite_count(&self) -> usize {
        self.pixels.iter().filter(|p| p.iter().any(|c| !c.is_finite())).count()
    }

    /// Writes `.png` (8-bit sRGB) or `.exr` (linear 32-bit float), chosen by the extension.
    pub fn save(&self, path: &Path) -> Result<(), ImageError> {
        let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let mut bytes = Vec::new();
        let encoded = match extension.as_deref() {
            Some("png") => self.to_srgb8().write_to(&mut Cursor::new(&mut bytes), image::ImageFormat::Png),
            Some("exr") => {
                let flat: Vec<f32> = self.pixels.iter().flatten().copied().collect();
                let image = image::Rgba32FImage::from_raw(self.width, self.height, flat).expect("size matches pixels");
                image.write_to(&mut Cursor::new(&mut bytes), image::ImageFormat::OpenExr)
            }
            _ => return Err(ImageError::UnknownExtension { path: path.into() }),
        };
        encoded.map_err(|source| ImageError::Encode { path: path.into(), source })?;
        crate::atomic_write::write_atomic(path, &bytes)
            .map_err(|source| ImageError::Write { path: path.into(), source })
    }
}
