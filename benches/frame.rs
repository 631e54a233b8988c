//! Frame preparation on the CPU: the incremental path (change detection, slots, culling) against
//! the naive one (full extraction, a write and a draw per object), 10k objects, 8 lights, 1%
//! of them moving each frame. `lantern bench` measures the whole grid of sizes, GPU time too.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use lantern::bench::{grid_scene, measure_incremental, measure_naive};
use lantern::render::headless::HeadlessRenderer;

fn frame_preparation(c: &mut Criterion) {
    let Ok(mut gpu) = HeadlessRenderer::new() else {
        eprintln!("!!! SKIPPING frame benchmark: no GPU adapter (install mesa-vulkan-drivers)");
        return;
    };
    let mut group = c.benchmark_group("frame 10k objects 8 lights 1% moving");
    group.sample_size(10);
    let mut scene = grid_scene(10_000, 8, 16);
    // Only the CPU preparation of each frame is timed, not the GPU's work.
    group.bench_function("incremental", |b| {
        b.iter_custom(|iterations| {
            (0..iterations)
                .map(|_| black_box(measure_incremental(&mut gpu, &mut scene, 0.01, 1).expect("renders").cpu_prepare))
                .sum()
        });
    });
    let mut naive_gpu = HeadlessRenderer::new().expect("adapter found above");
    let mut scene = grid_scene(10_000, 8, 16);
    group.bench_function("naive", |b| {
        b.iter_custom(|iterations| {
            (0..iterations)
                .map(|_| black_box(measure_naive(&mut naive_gpu, &mut scene, 0.01, 1).expect("renders").cpu_prepare))
                .sum()
        });
    });
    group.finish();
}

criterion_group!(benches, frame_preparation);
criterion_main!(benches);
