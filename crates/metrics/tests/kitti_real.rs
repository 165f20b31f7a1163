//! Golden numbers on real data: SiMpLE on KITTI 08 against the ground truth, KITTI projection of
//! the io reader, compared with the values of an independent implementation of docs/design.md §3,
//! to 1e-4 relative.

use slamcorr_io::{read_trajectory, TrajectoryFormat};
use slamcorr_metrics::{error_table, frame_errors, kitti_segments};
use std::path::{Path, PathBuf};

fn data() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    assert!(dir.is_dir(), "shared data missing at {} (tests need ../shared/data)", dir.display());
    dir
}

fn close(what: &str, got: f64, want: f64) {
    let rel = ((got - want) / want).abs();
    assert!(rel < 1e-4, "{what}: got {got}, expected {want} (relative difference {rel:e})");
}

#[test]
fn kitti_08_simple_online_matches_the_independent_implementation() {
    let d = data();
    let gt = read_trajectory(&d.join("kitti/poses/08.txt"), TrajectoryFormat::Kitti, None).expect("read gt");
    let est = read_trajectory(&d.join("kitti/simple_online/08.txt"), TrajectoryFormat::Kitti, None).expect("read est");
    let table = error_table(&frame_errors(&gt, &est).expect("frame errors"));
    assert_eq!(table.frames, 4070);
    close("lin RMSE cm", table.lin_m.rmse * 100.0, 3.05048);
    close("lin MSD cm", table.lin_m.msd * 100.0, -0.104456);
    close("rot RMSE deg", table.rot_rad.rmse.to_degrees(), 0.0289923);
    let k = kitti_segments(&gt, &est).expect("kitti").expect("08 is longer than 100 m");
    close("KITTI t_err %", k.t_err_pct, 0.603911);
    close("KITTI r_err deg/100m", k.r_err_deg_per_100m, 0.136958);
    eprintln!(
        "08: frames {} lin RMSE {:.6} cm, MSD {:.6} cm, rot RMSE {:.7} deg, KITTI {} segments t_err {:.6} % r_err {:.6} deg/100m",
        table.frames,
        table.lin_m.rmse * 100.0,
        table.lin_m.msd * 100.0,
        table.rot_rad.rmse.to_degrees(),
        k.segments,
        k.t_err_pct,
        k.r_err_deg_per_100m
    );
}

fn rel_close(what: &str, got: f64, want: f64, tol: f64) {
    let rel = (got - want).abs() / want.abs().max(1e-300);
    assert!(rel <= tol, "{what}: got {got:e}, independent {want:e} (relative difference {rel:e})");
}

/// All eleven SiMpLE sequences against `tests/golden/kitti_independent/simple_online.json`, made by
/// the numpy implementation beside it (homogeneous matrices, the devkit loop written out). Both
/// are f64, so they agree to 1e-9. The devkit's own angle formula (acos of the trace) and its
/// float32 path lengths move the figures by less than the 1e-4 (checked too).
#[test]
fn all_sequences_match_the_numpy_implementation() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/kitti_independent/simple_online.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let golden: serde_json::Value = serde_json::from_str(&text).expect("json");
    let seqs = golden["sequences"].as_object().expect("sequences");
    assert_eq!(seqs.len(), 11);
    let num = |v: &serde_json::Value| v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"));
    let d = data();
    for (seq, want) in seqs {
        let read = |dir: &str| {
            read_trajectory(&d.join(format!("kitti/{dir}/{seq}.txt")), TrajectoryFormat::Kitti, None)
                .unwrap_or_else(|e| panic!("{e}"))
        };
        let (gt, est) = (read("poses"), read("simple_online"));
        let table = error_table(&frame_errors(&gt, &est).expect("frame errors"));
        assert_eq!(table.frames as u64, want["frames"].as_u64().expect("frames"), "{seq}");
        for (name, got) in [("lin_m", table.lin_m), ("rot_rad", table.rot_rad), ("lateral_m", table.lateral_m)] {
            rel_close(&format!("{seq} {name} mae"), got.mae, num(&want[name]["mae"]), 1e-9);
            rel_close(&format!("{seq} {name} rmse"), got.rmse, num(&want[name]["rmse"]), 1e-9);
            rel_close(&format!("{seq} {name} msd"), got.msd, num(&want[name]["msd"]), 1e-9);
        }
        let k = kitti_segments(&gt, &est).expect("kitti").expect("every sequence is longer than 100 m");
        let wk = &want["kitti"];
        assert_eq!(k.segments as u64, wk["segments"].as_u64().expect("segments"), "{seq}");
        rel_close(&format!("{seq} t_err"), k.t_err_pct, num(&wk["t_err_pct"]), 1e-9);
        rel_close(&format!("{seq} r_err"), k.r_err_deg_per_100m, num(&wk["r_err_deg_per_100m"]), 1e-9);
        for variant in ["kitti_acos_angle", "kitti_float32_distances"] {
            let tol = if variant == "kitti_acos_angle" { 1e-8 } else { 1e-4 };
            rel_close(&format!("{seq} t_err vs {variant}"), k.t_err_pct, num(&want[variant]["t_err_pct"]), tol);
            rel_close(
                &format!("{seq} r_err vs {variant}"),
                k.r_err_deg_per_100m,
                num(&want[variant]["r_err_deg_per_100m"]),
                tol,
            );
        }
        let wl = wk["per_length"].as_array().expect("per_length");
        assert_eq!(k.per_length.len(), wl.len(), "{seq}");
        for (l, w) in k.per_length.iter().zip(wl) {
            assert_eq!(
                (l.length_m, l.segments as u64),
                (num(&w["length_m"]), w["segments"].as_u64().expect("n")),
                "{seq}"
            );
            rel_close(&format!("{seq} {} m t_err", l.length_m), l.t_err_pct, num(&w["t_err_pct"]), 1e-9);
            rel_close(
                &format!("{seq} {} m r_err", l.length_m),
                l.r_err_deg_per_100m,
                num(&w["r_err_deg_per_100m"]),
                1e-9,
            );
        }
    }
}
