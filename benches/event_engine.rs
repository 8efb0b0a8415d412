//! Criterion benches of the event-driven engine: the elastic hard-disk gas
//! and the driven paper scene, timed per 10⁵ collisions from a running start.

use casimir::engine::Engine;
use casimir::engine::event::EventEngine;
use casimir::observe::Tally;
use casimir::scene;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn bench_scene(c: &mut Criterion, name: &str) {
    let s = scene::preset(name, &[]).unwrap();
    let mut group = c.benchmark_group(name);
    const COLLISIONS: u64 = 100_000;
    group.throughput(Throughput::Elements(COLLISIONS));
    group.sample_size(10);
    group.bench_function("100k_collisions", |b| {
        let mut e = EventEngine::new(&s).unwrap();
        let mut tallies = vec![Tally::start(s.intruders.len(), 0.0)];
        e.advance(1.0, &mut tallies).unwrap();
        b.iter(|| {
            let target = e.counts().collisions + COLLISIONS;
            let mut t = e.time();
            while e.counts().collisions < target {
                t += 0.05;
                e.advance(t, &mut tallies).unwrap();
            }
        });
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    bench_scene(c, "elastic-disks");
    bench_scene(c, "paper-l80");
}

criterion_group!(event_engine, benches);
criterion_main!(event_engine);
