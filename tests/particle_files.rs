//! Particle files: this program's own format round-trips; the original code's format reads.

use glam::DVec3;
use granflow::config::ParticleFormat;
use granflow::dem::state::Grains;
use granflow::scene::particle_file::{read, write};

#[test]
fn own_format_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let mut g = Grains::default();
    g.push(DVec3::new(0.01, 0.0012, 0.0305), 1.02e-3, 3750.0, DVec3::new(0.1, 0.0, -0.2), DVec3::new(0.0, 3.0, 0.0));
    g.push(DVec3::new(0.0123456789012345, 0.0011, 0.001), 0.97e-3, 3750.0, DVec3::ZERO, DVec3::ZERO);
    let p = dir.path().join("a.particles");
    write(&p, &g).unwrap();
    let r = read(&p, ParticleFormat::Auto, 3750.0, [0.0; 3], 1.0).unwrap();
    assert_eq!(r.len(), 2);
    for i in 0..2 {
        assert!((r.pos(i) - g.pos(i)).length() < 1e-15);
        assert!((r.vel(i) - g.vel(i)).length() < 1e-9);
        assert!((r.radius[i] - g.radius[i]).abs() < 1e-18);
        assert!((r.mass[i] - g.mass[i]).abs() / g.mass[i] < 1e-12);
    }
}

#[test]
fn original_format_reads_with_translate_and_scale() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("orig.dat");
    std::fs::write(
        &p,
        "2\n1 1 0.001 0.010 0.0012 0.020 0 0 0 0 0 0 1 0 0 0\n2 1 0.00095 0.012 0.0012 0.020 0.5 0 0 0 1 0 1 0 0 0\n",
    )
    .unwrap();
    let g = read(&p, ParticleFormat::Auto, 3750.0, [0.001, 0.0, 0.0], 2.0).unwrap();
    assert_eq!(g.len(), 2);
    assert!((g.radius[1] - 0.0019).abs() < 1e-15);
    assert!((g.pos(0) - DVec3::new(0.021, 0.0024, 0.040)).length() < 1e-15);
    assert!((g.vel(1).x - 0.5).abs() < 1e-15);
    assert!((g.omega(1).y - 1.0).abs() < 1e-15);
}

#[test]
fn a_wrong_count_or_a_bad_number_is_reported_with_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.dat");
    std::fs::write(&p, "3\n1 1 0.001 0.010 0.0012 0.020 0 0 0 0 0 0\n").unwrap();
    let e = read(&p, ParticleFormat::Original, 3750.0, [0.0; 3], 1.0).unwrap_err().to_string();
    assert!(e.contains("header says 3 grains, found 1"), "{e}");
    std::fs::write(&p, "1\n1 1 0.001 0.01x 0.0012 0.020 0 0 0 0 0 0\n").unwrap();
    let e = read(&p, ParticleFormat::Original, 3750.0, [0.0; 3], 1.0).unwrap_err().to_string();
    assert!(e.contains("bad.dat:2") && e.contains("not a number"), "{e}");
}

/// A state this program settled is its own output: soft contacts settle with deep overlaps
/// (the column at k_n = 300 N/m: 14% of a radius), which the overlap limit of particle files
/// from elsewhere would refuse. `read_prepared` takes it (with a warning); `read` still
/// refuses it as input.
#[test]
fn a_settled_state_with_deep_soft_overlaps_is_read_back_but_refused_as_input() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("soft.particles");
    // two grains of 1 mm overlapping by 0.14 mm
    std::fs::write(&path, "# granflow particles v1\n2\n0.001 0.01 0.0012 0.01 0 0 0 0 0 0\n0.001 0.01186 0.0012 0.01 0 0 0 0 0 0\n").unwrap();
    let err = granflow::scene::particle_file::read(&path, granflow::config::ParticleFormat::Granflow, 2500.0, [0.0; 3], 1.0).unwrap_err().to_string();
    assert!(err.contains("14% of the smaller radius"), "{err}");
    let g = granflow::scene::particle_file::read_prepared(&path, 2500.0).unwrap();
    assert_eq!(g.len(), 2);
}
