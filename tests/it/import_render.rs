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

/// An OBJ height field of `cells` x `cells` quads (two triangles each), waved so it shadows
/// itself, with a post standing on it that casts a shadow across it.
fn wavy_field_obj(cells: u32) -> String {
    use std::fmt::Write as _;
    let mut text = String::new();
    let side = cells + 1;
    for y in 0..side {
        for x in 0..side {
            let (u, v) = (f64::from(x) / f64::from(cells), f64::from(y) / f64::from(cells));
            let h = 0.08 * (u * 19.0).sin() * (v * 13.0).cos();
            writeln!(text, "v {} {h} {}", 4.0 * u - 2.0, 4.0 * v - 2.0).unwrap();
        }
    }
    for y in 0..cells {
        for x in 0..cells {
            let a = y * side + x + 1;
            writeln!(text, "f {a} {} {} {}", a + side, a + side + 1, a + 1).unwrap();
        }
    }
    let base = side * side;
    for (x, y, z) in [(-0.1, 0.0, -0.1), (0.1, 0.0, -0.1), (0.1, 0.0, 0.1), (-0.1, 0.0, 0.1)] {
        writeln!(text, "v {x} {y} {z}\nv {x} 1.2 {z}").unwrap();
    }
    for k in 0..4 {
        let (a, b) = (base + 1 + 2 * k, base + 1 + 2 * ((k + 1) % 4));
        writeln!(text, "f {a} {b} {} {}", b + 1, a + 1).unwrap();
    }
    text
}

#[test]
fn a_mesh_prepared_ahead_draws_what_one_prepared_by_the_frame_draws() {
    use lantern::render::mesh_prep::{PREPARE_ABOVE_TRIANGLES, Parts, PreparedMesh};
    let Some(mut fresh) = gpu() else { return };
    let Some(mut ahead) = gpu() else { return };
    let folder = tempfile::tempdir().unwrap();
    let path = folder.path().join("field.obj");
    std::fs::write(&path, wavy_field_obj(150)).unwrap();
    let mut scene = lantern::cli::load_scene(Some(&path)).unwrap();
    let mut view = SceneView::extract(&mut scene, &ViewOptions::default()).unwrap();
    // Exact shadows from every light, so the prepared BVH is what they trace.
    for light in &mut view.lights {
        light.shadows = true;
    }
    let big: Vec<_> = view.meshes.values().filter(|m| m.triangle_count() > PREPARE_ABOVE_TRIANGLES).collect();
    assert_eq!(big.len(), 1, "the field is big enough to be prepared ahead");
    for mesh in big {
        let prepared = PreparedMesh::new(mesh, Parts { coarse: true, shadow_bvh: true });
        ahead.pass_mut().prepared_meshes().add(prepared);
    }
    assert_eq!(ahead.pass_mut().prepared_meshes().len(), 1);
    let by_the_frame = fresh.render(&view, 320, 240).unwrap();
    let prepared_ahead = ahead.render(&view, 320, 240).unwrap();
    assert!(ahead.pass_mut().prepared_meshes().is_empty(), "the frame took every part it was given");
    assert_eq!(fresh.pass_mut().shadow_stats(), ahead.pass_mut().shadow_stats(), "the same shadow BVH was uploaded");
    let bits = |image: &lantern::image_io::LinearImage| -> Vec<[u32; 4]> {
        image.pixels.iter().map(|p| p.map(f32::to_bits)).collect()
    };
    assert!(bits(&by_the_frame) == bits(&prepared_ahead), "the two pictures differ");
    // And the post's shadow is on the field: the picture is not uniformly lit.
    let lit: std::collections::HashSet<u32> = by_the_frame.pixels.iter().map(|p| p[0].to_bits()).collect();
    assert!(lit.len() > 100, "{} distinct reds", lit.len());
}
