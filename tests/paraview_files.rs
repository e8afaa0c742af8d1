//! ParaView-ready output: every file format the program writes is read back
//! (`output::vtk_read`: XML, appended zlib blocks) and checked against the run: the `.pvd`
//! references, the pieces of `.pvtu` / `.pvti` files, array names, types and sizes, field
//! data (time, units, legend), and invariants of the data (ids, the mass in a cropped
//! lattice frame against the summary, forces in the t = 0 frame).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use granflow::output::vtk_read::{read, read_pvd, VtkFile};

mod common;

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_granflow-gpu"))
}

fn run(config: &str, out: &Path, sets: &[String]) {
    let mut c = Command::new(exe());
    c.args(["run", config, "--backend", "cpu", "--quiet", "--out"]).arg(out);
    for s in sets {
        c.args(["--set", s]);
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn dem_sets(dir: &Path, extra: &[&str]) -> Vec<String> {
    let mut v = common::small_column_sets(dir);
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The collection's entries: each file once, times rising, each file there.
fn entries(out: &Path, pvd: &str) -> Vec<(f64, String)> {
    let e = read_pvd(&out.join(pvd)).unwrap();
    assert!(e.len() >= 2, "{pvd}: {e:?}");
    let unique: BTreeSet<&String> = e.iter().map(|(_, f)| f).collect();
    assert_eq!(unique.len(), e.len(), "{pvd} lists a file twice: {e:?}");
    assert!(e.windows(2).all(|w| w[0].0 < w[1].0), "{pvd}: times do not rise: {e:?}");
    for (_, f) in &e {
        assert!(out.join(f).is_file(), "{pvd} lists {f}, which is not there");
    }
    e
}

/// Read a frame: a single file, or a parallel file with its pieces (checked: the pieces
/// exist, carry the arrays the parallel file lists with the same types). Returns the
/// parallel file (or the file) and the pieces (or the file itself).
fn frame(out: &Path, name: &str) -> (VtkFile, Vec<VtkFile>) {
    let path = out.join(name);
    let f = read(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    if !f.kind.starts_with('P') {
        return (f.clone(), vec![f]);
    }
    assert!(f.pieces.len() >= 2, "{name}: {} pieces", f.pieces.len());
    let pieces: Vec<VtkFile> = f
        .pieces
        .iter()
        .map(|p| {
            let src = path.parent().unwrap().join(&p["Source"]);
            let piece = read(&src).unwrap_or_else(|e| panic!("{}: {e}", src.display()));
            assert_eq!(format!("P{}", piece.kind), f.kind, "{}", src.display());
            for a in f.arrays.iter() {
                let section = a.section.strip_prefix('P').unwrap_or(&a.section);
                let pa = piece.array(section, &a.name).unwrap_or_else(|| panic!("{} lacks {}", src.display(), a.name));
                assert_eq!((pa.vtk_type.as_str(), pa.components), (a.vtk_type.as_str(), a.components), "{}: {}", src.display(), a.name);
            }
            piece
        })
        .collect();
    (f, pieces)
}

fn check_grain_frames(out: &Path, pieces_expected: usize) {
    let s = summary(out);
    let n = s["grains"].as_u64().unwrap() as usize;
    let rho = 3750.0;
    let e = entries(out, "grains.pvd");
    for (k, (t, name)) in e.iter().enumerate() {
        let (head, pieces) = frame(out, name);
        assert_eq!(pieces.len(), pieces_expected, "{name}");
        assert_eq!(head.field_numbers["TimeValue"][0], *t, "{name}: TimeValue against the collection");
        assert!(head.field_strings["units"].iter().any(|u| u == "velocity: m/s"), "{name}: {:?}", head.field_strings);
        let mut ids = Vec::new();
        let (mut force_sum, mut contacts) = (0.0, 0.0);
        for p in &pieces {
            let pts = p.array("Points", "Points").unwrap().tuples();
            for a in ["id", "radius", "mass", "type", "velocity", "angular_velocity", "force", "contacts"] {
                assert_eq!(p.array("PointData", a).unwrap().tuples(), pts, "{name}: {a}");
            }
            assert_eq!(p.array("Cells", "connectivity").unwrap().tuples(), pts);
            ids.extend(p.array("PointData", "id").unwrap().as_f64());
            let r = p.array("PointData", "radius").unwrap().as_f64();
            let m = p.array("PointData", "mass").unwrap().as_f64();
            for (r, m) in r.iter().zip(&m) {
                let want = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
                assert!((m - want).abs() < 1e-5 * want, "{name}: mass {m} against {want} of radius {r}");
            }
            force_sum += p.array("PointData", "force").unwrap().as_f64().iter().map(|f| f.abs()).sum::<f64>();
            contacts += p.array("PointData", "contacts").unwrap().as_f64().iter().sum::<f64>();
        }
        ids.sort_by(f64::total_cmp);
        assert_eq!(ids, (0..n).map(|i| i as f64).collect::<Vec<_>>(), "{name}: ids");
        if k == 0 {
            // the settled pile's first frame carries the forces of a first evaluation
            assert!(force_sum > 0.0 && contacts >= n as f64, "{name}: t = 0 frame without forces ({force_sum} N, {contacts} contacts)");
        }
    }
}

#[test]
fn grain_frames_read_back_in_one_file_and_in_pieces() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/column.toml");
    let one = dir.path().join("one");
    run(cfg, &one, &dem_sets(dir.path(), &[]));
    check_grain_frames(&one, 1);
    let parts = dir.path().join("pieces");
    run(cfg, &parts, &dem_sets(dir.path(), &["output.pieces=3", "output.background=false"]));
    check_grain_frames(&parts, 3);
    // f64, uncompressed: the same numbers as the f32 compressed file, to f32 rounding
    let wide = dir.path().join("f64");
    run(cfg, &wide, &dem_sets(dir.path(), &["output.precision=\"f64\"", "output.compression=0"]));
    check_grain_frames(&wide, 1);
    let last = |out: &Path| {
        let e = read_pvd(&out.join("grains.pvd")).unwrap();
        read(&out.join(&e.last().unwrap().1)).unwrap()
    };
    let (a, b) = (last(&one), last(&wide));
    assert_eq!(b.array("Points", "Points").unwrap().vtk_type, "Float64");
    for name in ["velocity", "force"] {
        let (x, y) = (a.array("PointData", name).unwrap().as_f64(), b.array("PointData", name).unwrap().as_f64());
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (x, y) in x.iter().zip(&y) {
            assert!((x - y).abs() <= 1e-6 * scale, "{name}: {x} against {y}");
        }
    }
    // fewer fields when asked
    let few = dir.path().join("few");
    run(cfg, &few, &dem_sets(dir.path(), &["output.grain_fields=[\"velocity\"]"]));
    assert_eq!(last(&few).names("PointData"), vec!["velocity"]);
}

fn lbm_sets(extra: &[&str]) -> Vec<String> {
    ["lbm.unit_length=8e-3", "lbm.unit_time=1e-5", "run.max_time=0.05", "run.fluid_output_interval=0.02", "run.series_interval=0.005"]
        .iter()
        .chain(extra)
        .map(|s| s.to_string())
        .collect()
}

/// The node count of an extent `x0 x1 y0 y1 z0 z1` (in points).
fn cells(e: &[i64]) -> usize {
    (0..3).map(|a| (e[2 * a + 1] - e[2 * a]) as usize).product()
}

fn check_fluid_frames(out: &Path, pieces_expected: usize) -> usize {
    let s = summary(out);
    let e = entries(out, "fluid.pvd");
    let mut last_nodes = 0;
    for (t, name) in &e {
        let (head, pieces) = frame(out, name);
        assert_eq!(pieces.len(), pieces_expected, "{name}");
        let whole_el = if head.kind.starts_with('P') { "PImageData" } else { "ImageData" };
        let whole = head.ints(whole_el, "WholeExtent").unwrap();
        assert_eq!(head.field_numbers["TimeValue"][0], *t);
        assert_eq!(head.field_strings["cell_type_legend"].len(), 4, "{name}");
        let dims = &head.field_numbers["lattice_nodes"];
        assert!(cells(&whole) <= dims.iter().product::<f64>() as usize);
        // the pieces tile the whole extent
        let mut covered = 0;
        let mut mass = 0.0;
        for (p, meta) in pieces.iter().zip(head.pieces.iter()) {
            let ext: Vec<i64> = meta["Extent"].split_whitespace().map(|v| v.parse().unwrap()).collect();
            let n = cells(&ext);
            covered += n;
            for a in ["cell_type", "fill", "velocity", "pressure", "density", "viscosity", "mass"] {
                assert_eq!(p.array("CellData", a).unwrap().tuples(), n, "{name}: {a}");
            }
            let ty = p.array("CellData", "cell_type").unwrap().as_f64();
            let rho = p.array("CellData", "density").unwrap().as_f64();
            for (ty, rho) in ty.iter().zip(&rho) {
                if *ty == 1.0 || *ty == 2.0 {
                    assert!((rho - 1713.0).abs() < 300.0, "{name}: density {rho} in a fluid node");
                } else {
                    assert_eq!(*rho, 0.0);
                }
            }
            mass += p.array("CellData", "mass").unwrap().as_f64().iter().sum::<f64>();
        }
        assert_eq!(covered, cells(&whole), "{name}: pieces against the whole extent");
        if name == &e.last().unwrap().1 {
            // the cropped frame holds all the material
            let m = s["mass_final_kg"].as_f64().unwrap();
            assert!((mass - m).abs() < 1e-5 * m, "{name}: {mass} kg in the frame, {m} kg in the summary");
            last_nodes = cells(&whole);
        }
    }
    last_nodes
}

#[test]
fn fluid_frames_are_cropped_to_the_material_and_read_back_in_pieces() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/obstacle_lbm.toml");
    let cropped = dir.path().join("cropped");
    run(cfg, &cropped, &lbm_sets(&[]));
    let n_crop = check_fluid_frames(&cropped, 1);
    let slabs = dir.path().join("slabs");
    run(cfg, &slabs, &lbm_sets(&["output.pieces=4"]));
    check_fluid_frames(&slabs, 4);
    let whole = dir.path().join("whole");
    run(cfg, &whole, &lbm_sets(&["output.crop=false"]));
    let n_whole = check_fluid_frames(&whole, 1);
    assert!(n_crop < n_whole, "cropped {n_crop} nodes, whole {n_whole}");
    let dims: f64 = read(&whole.join(&read_pvd(&whole.join("fluid.pvd")).unwrap()[0].1)).unwrap().field_numbers["lattice_nodes"].iter().product();
    assert_eq!(n_whole, dims as usize);
}
