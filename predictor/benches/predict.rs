//! Host evaluation time of one full chain evaluation (moisture → load →
//! parameters → displacement and disc limit), with criterion.
//!
//! Run: `cargo bench -p fertibond-predictor --bench predict`. Prints the time
//! per call for each inverse mode and for the saturating variant.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fertibond_predictor::{builtin, InverseMode, Predictor, SpreaderGeometry};

fn bench(c: &mut Criterion) {
    let set = builtin::paper();
    let geometry = SpreaderGeometry {
        vane_entry_radius_m: 0.1,
        safety_factor: 1.5,
    };
    let Ok(p) = Predictor::new(&set) else {
        eprintln!("the built-in paper set does not compile");
        return;
    };
    // Moistures spread over the feasible range (7.4 to 18 %).
    let ms: Vec<f32> = (0..64).map(|i| 7.4 + 10.6 * i as f32 / 63.0).collect();
    c.bench_function("predict minimum-distance (per call)", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % ms.len();
            black_box(p.predict(black_box(ms[i]), &geometry))
        })
    });
    if let Ok(t) = p.clone().with_mode(InverseMode::Table9) {
        c.bench_function("predict table9 (per call)", |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % ms.len();
                black_box(t.predict(black_box(ms[i]), &geometry))
            })
        });
    }
    c.bench_function("predict_saturating minimum-distance (per call)", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % ms.len();
            black_box(p.predict_saturating(black_box(ms[i] + 1.0), &geometry))
        })
    });
    c.bench_function("Predictor::new (compile the set)", |b| {
        b.iter(|| black_box(Predictor::new(black_box(&set))))
    });
}

#[allow(missing_docs)]
mod group {
    use super::*;
    criterion_group!(benches, bench);
}
use group::benches;
criterion_main!(benches);
