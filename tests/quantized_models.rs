//! `KHR_mesh_quantization` (as `gltfpack` writes it): positions and UVs as normalised 16-bit
//! integers, dequantised by the node's transform, take a decal where the same model in floats
//! does.

mod common;

#[test]
fn a_quantized_model_takes_the_decal_where_its_float_twin_does() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (float, quantized) = (
        dir.path().join("float.gltf"),
        dir.path().join("quantized.gltf"),
    );
    common::half_cylinder_gltf(&float, false);
    common::half_cylinder_gltf(&quantized, true);
    let bake = common::half_cylinder_bake;
    let (a, b) = (bake(&float), bake(&quantized));
    let (pa, pb) = (
        common::covered_map(&a.decals[0].bake.materials[0]),
        common::covered_map(&b.decals[0].bake.materials[0]),
    );
    let (both, worst) = common::map_agreement(&pa, &pb);
    println!(
        "covered: {} float, {} quantised, {both} both; max map difference {worst:.2e}",
        pa.len(),
        pb.len()
    );
    assert!(pa.len() > 5_000, "{}", pa.len());
    assert!(both as f64 >= 0.999 * pa.len().max(pb.len()) as f64);
    assert!(worst < 1e-4, "{worst}");
}
