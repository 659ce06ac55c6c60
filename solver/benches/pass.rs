//! The standard pass: the reference baseline (both rails +0.2 mm, λ = 0.1 m, 300 km/h), from
//! 1.8 m before the weld to 1.0 m after it, at the default numerics (which pass the 1 %
//! convergence tests), elastic and rigid wheelset on the shipped system (the rail head on its
//! web and the contact-patch filter on), and the elastic one on the earlier beam model
//! (data/synthetic/systems/beam_model_v1.toml: both off, Zhai's worn-type G, 100 kg boxes,
//! 200 kN·s/m), to see what the mechanisms and the fit cost.
use criterion::{Criterion, criterion_group, criterion_main};
use weldcheck_solver::{RunParams, simulate};

fn baseline(elastic: bool) -> RunParams {
    let mut p = RunParams::default();
    p.left.weld_mm = 0.2;
    p.right.weld_mm = 0.2;
    p.vehicle.elastic = elastic;
    p
}

fn pass(c: &mut Criterion) {
    let mut g = c.benchmark_group("standard_pass");
    g.sample_size(20);
    for (name, elastic) in [("elastic_wheelset", true), ("rigid_wheelset", false)] {
        let p = baseline(elastic).validate().unwrap();
        g.bench_function(name, |b| b.iter(|| simulate(&p).unwrap().summary));
    }
    let mut p = baseline(true);
    p.track.rail_head.enabled = false;
    p.contact.patch_filter = false;
    p.contact.model = weldcheck_solver::params::ContactModel::ZhaiWorn;
    p.vehicle.wheelset.axle_box_mass_kg = 100.0;
    p.track.fastener_damping_ns_per_m = 200e3;
    let p = p.validate().unwrap();
    g.bench_function("elastic_wheelset_beam_model_v1", |b| b.iter(|| simulate(&p).unwrap().summary));
    g.finish();
}

criterion_group!(benches, pass);
criterion_main!(benches);
