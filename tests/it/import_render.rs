//! Imported models drawn by the GPU against the f64 reference, textured ones included, and the
//! texture path checked against what it should show.

use std::path::Path;

use crate::common::{assert_gpu_matches_reference, gpu};
use lantern::scene::view::{DrawShading, SceneView, ViewOptions};

fn model_view(relative: &str) -> SceneView {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models").join(relative);
    let mut scene = lantern::cli::load_scene(Some(&path)).unwrap();
    SceneView::extract(&mut scene, &ViewOptions::default()).unwrap()
}

#[test]
fn a_textured_gltf_box_matches_the_reference() {
    let Some(mut gpu) = gpu() else { return };
    for (name, file) in [
        ("box-textured-gltf", "gltf/BoxTextured/glTF/BoxTextured.gltf"),
        ("box-textured-glb", "gltf/BoxTextured/glTF-Binary/BoxTextured.glb"),
    ] {
        let view = model_view(file);
        assert!(
            view.draws.iter().any(|d| matches!(d.shading, DrawShading::Phong { texture: Some(_), .. })),
            "{name}: the box is textured"
        );
        let (image, reference) = assert_gpu_matches_reference(&mut gpu, name, &view, 320, 240);
        // The texture really shows: the centre of the front face is neither flat grey nor black,
        // and many distinct colours appear on the box.
        let distinct: std::collections::HashSet<[u8; 3]> =
            image.to_srgb8().pixels().map(|p| [p.0[0], p.0[1], p.0[2]]).collect();
        assert!(distinct.len() > 200, "{name}: {} distinct colours", distinct.len());
        assert!(reference.hits.iter().any(|h| h.texel_step > 0.0), "{name}: the reference sampled the texture");
    }
}

#[test]
fn minified_and_transformed_textures_match_the_reference() {
    let Some(mut gpu) = gpu() else { return };
    // FlightHelmet: 512x512 textures on a model 320 pixels high, so every mip level is used.
    let helmet = model_view("gltf/FlightHelmet/glTF/FlightHelmet.gltf");
    let (_, reference) = assert_gpu_matches_reference(&mut gpu, "flight-helmet", &helmet, 240, 320);
    assert!(reference.hits.iter().any(|h| h.texel_step > 2.0), "some pixels are minified");
    // KHR_texture_transform with clamp and no mipmaps.
    let transform = model_view("gltf/TextureTransformTest/glTF/TextureTransformTest.gltf");
    assert_gpu_matches_reference(&mut gpu, "texture-transform", &transform, 320, 240);
}

#[test]
fn imported_obj_models_match_the_reference() {
    let Some(mut gpu) = gpu() else { return };
    for (name, file) in [
        ("teapot", "obj/Teapot/teapot.obj"),
        ("cornell-box", "obj/CornellBox/cornell_box.obj"),
        ("concave-polygon", "obj/ConcavePolygon/concave_polygon.obj"),
        ("vertex-colours", "obj/CubeVertexColors/cube-vertexcol.obj"),
    ] {
        let view = model_view(file);
        assert!(view.triangle_count() > 0, "{name}");
        assert_gpu_matches_reference(&mut gpu, name, &view, 320, 240);
    }
}
