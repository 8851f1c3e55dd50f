//! Feature extraction speed at 160x120 (issue goal: >= 100 frames/s on 2 cores), per stage and
//! for the whole pass, on a synthetic figure swinging an arm.

use augmg_core::features::flow::optical_flow;
use augmg_core::features::{
    extract, ExtractParams, FlowParams, GrayVideo, Sift3d, Sift3dParams, Volume,
};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;

#[path = "../tests/common/arm_video.rs"]
mod arm_video;
use arm_video::{video, H, W};

fn bench(c: &mut Criterion) {
    let frames = 40;
    let data = video(frames);
    let v = GrayVideo::new(&data, W, H).unwrap();
    let params = ExtractParams::default();
    let mut g = c.benchmark_group("features_160x120");
    g.sample_size(10);
    g.throughput(Throughput::Elements(frames as u64));
    g.bench_function("extract (frames/s)", |b| {
        b.iter(|| black_box(extract(&v, &params).unwrap()))
    });
    g.throughput(Throughput::Elements(1));
    g.bench_function("optical_flow (pairs/s)", |b| {
        b.iter(|| {
            black_box(optical_flow(
                v.frame(10),
                v.frame(9),
                W,
                H,
                &FlowParams::default(),
            ))
        })
    });
    let sift = Sift3d::new(Sift3dParams::default()).unwrap();
    let vol = Volume::new(&data, W, H, frames).unwrap();
    g.throughput(Throughput::Elements(10));
    g.bench_function("sift3d x10 (descriptors/s)", |b| {
        b.iter(|| {
            for i in 0..10 {
                black_box(sift.describe(&vol, 70 + i, 50, 20));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
