//! A texture's image file as an export writes it: the file it was decoded from, without what
//! makes a glTF reader show other colours or another orientation than Lantern does. Lantern
//! decodes PNG and JPEG as plain sRGB, ignoring colour profiles, gamma and Exif orientation; a
//! browser applies them. So a PNG keeps only its image chunks (`IHDR`, `PLTE`, `tRNS`, `IDAT`,
//! `IEND`: the pixels, compressed data copied as it is), and a JPEG loses its Exif (APP1) and ICC
//! profile (APP2) segments. The glTF validator then has nothing to warn of
//! (`IMAGE_FEATURES_UNSUPPORTED`). A file that does not parse as expected is encoded again.

use std::sync::Arc;

use crate::assets::texture::EncodedImage;

/// The bytes to write for `encoded`: shared when nothing had to go; `None` where the file does
/// not parse (encode the texels instead).
pub fn for_gltf(encoded: &EncodedImage) -> Option<Arc<[u8]>> {
    let kept = match encoded.mime_type {
        "image/png" => png_image_chunks(&encoded.bytes)?,
        "image/jpeg" => jpeg_without_metadata(&encoded.bytes)?,
        _ => return None,
    };
    Some(if kept.len() == encoded.bytes.len() { encoded.bytes.clone() } else { kept.into() })
}

const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

/// The PNG with only the chunks that make its pixels, each copied whole (its CRC with it).
fn png_image_chunks(bytes: &[u8]) -> Option<Vec<u8>> {
    let mut rest = bytes.strip_prefix(PNG_SIGNATURE)?;
    let mut out = PNG_SIGNATURE.to_vec();
    let mut saw_data = false;
    loop {
        let length = u32::from_be_bytes(rest.get(..4)?.try_into().ok()?) as usize;
        let kind: [u8; 4] = rest.get(4..8)?.try_into().ok()?;
        let chunk = rest.get(..12usize.checked_add(length)?)?;
        if matches!(&kind, b"IHDR" | b"PLTE" | b"tRNS" | b"IDAT" | b"IEND") {
            out.extend_from_slice(chunk);
        }
        saw_data |= &kind == b"IDAT";
        rest = &rest[chunk.len()..];
        if &kind == b"IEND" {
            return saw_data.then_some(out);
        }
    }
}

/// The JPEG without its APP1 (Exif, XMP) and APP2 (ICC profile) segments; everything from the
/// start of scan on is copied as it is.
fn jpeg_without_metadata(bytes: &[u8]) -> Option<Vec<u8>> {
    let mut rest = bytes.strip_prefix(&[0xFF, 0xD8])?;
    let mut out = vec![0xFF, 0xD8];
    loop {
        let marker_at = rest.iter().position(|&b| b != 0xFF)?;
        if marker_at == 0 {
            return None;
        }
        // A marker is 0xFF (any number of them, as fill) and a byte that is not 0xFF.
        let marker = rest[marker_at];
        if marker == 0xDA {
            out.extend_from_slice(&rest[marker_at - 1..]);
            return Some(out);
        }
        // The end of the image, or a marker without a length, before any scan: not a JPEG
        // that decodes.
        if marker == 0xD9 || marker == 0x01 || (0xD0..=0xD8).contains(&marker) {
            return None;
        }
        let body = &rest[marker_at + 1..];
        let length = usize::from(u16::from_be_bytes(body.get(..2)?.try_into().ok()?));
        let segment = body.get(..length).filter(|_| length >= 2)?;
        if !matches!(marker, 0xE1 | 0xE2) {
            out.extend_from_slice(&[0xFF, marker]);
            out.extend_from_slice(segment);
        }
        rest = &body[length..];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunk(kind: [u8; 4], data: &[u8]) -> Vec<u8> {
        let mut out = (data.len() as u32).to_be_bytes().to_vec();
        out.extend_from_slice(&kind);
        out.extend_from_slice(data);
        out.extend_from_slice(&[1, 2, 3, 4]);
        out
    }

    #[test]
    fn a_png_keeps_its_image_chunks_only() {
        let mut png = PNG_SIGNATURE.to_vec();
        for (kind, data) in [(*b"IHDR", &b"head"[..]), (*b"iCCP", b"profile"), (*b"IDAT", b"pixels"), (*b"IEND", b"")] {
            png.extend(chunk(kind, data));
        }
        let kept = png_image_chunks(&png).unwrap();
        let mut expected = PNG_SIGNATURE.to_vec();
        for (kind, data) in [(*b"IHDR", &b"head"[..]), (*b"IDAT", b"pixels"), (*b"IEND", b"")] {
            expected.extend(chunk(kind, data));
        }
        assert_eq!(kept, expected);
        assert_eq!(png_image_chunks(&png[..png.len() - 3]), None, "cut short");
        assert_eq!(png_image_chunks(b"not a png"), None);
    }

    #[test]
    fn a_png_the_image_crate_writes_decodes_the_same_after() {
        let image = image::RgbaImage::from_fn(3, 2, |x, y| image::Rgba([x as u8 * 80, y as u8 * 90, 7, 255]));
        let mut png = Vec::new();
        image.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
        let kept = png_image_chunks(&png).unwrap();
        assert_eq!(image::load_from_memory(&kept).unwrap().into_rgba8(), image);
    }

    #[test]
    fn a_jpeg_loses_exif_and_icc_and_keeps_the_rest() {
        let segment = |marker: u8, data: &[u8]| {
            let mut out = vec![0xFF, marker];
            out.extend_from_slice(&((data.len() + 2) as u16).to_be_bytes());
            out.extend_from_slice(data);
            out
        };
        let mut jpeg = vec![0xFF, 0xD8];
        jpeg.extend(segment(0xE0, b"JFIF\0"));
        jpeg.extend(segment(0xE1, b"Exif\0\0orientation"));
        jpeg.extend(segment(0xE2, b"ICC_PROFILE\0"));
        jpeg.extend(segment(0xDB, b"tables"));
        let scan = [0xFF, 0xDA, 0x00, 0x02, 0x12, 0xFF, 0x00, 0x34, 0xFF, 0xD9];
        jpeg.extend_from_slice(&scan);
        let mut expected = vec![0xFF, 0xD8];
        expected.extend(segment(0xE0, b"JFIF\0"));
        expected.extend(segment(0xDB, b"tables"));
        expected.extend_from_slice(&scan);
        assert_eq!(jpeg_without_metadata(&jpeg).unwrap(), expected);
        assert_eq!(jpeg_without_metadata(&jpeg[..8]), None, "cut short");
    }

    #[test]
    fn a_jpeg_the_image_crate_writes_decodes_the_same_after() {
        let image = image::RgbImage::from_fn(16, 8, |x, y| image::Rgb([x as u8 * 15, y as u8 * 30, 100]));
        let mut jpeg = Vec::new();
        image.write_to(&mut std::io::Cursor::new(&mut jpeg), image::ImageFormat::Jpeg).unwrap();
        let kept = jpeg_without_metadata(&jpeg).unwrap();
        assert_eq!(
            image::load_from_memory(&kept).unwrap().into_rgb8(),
            image::load_from_memory(&jpeg).unwrap().into_rgb8()
        );
    }
}
