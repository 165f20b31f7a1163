//! The seed paper's own numbers (`seed-paper.txt`, Tables II–V and VII, typed in by hand), shown
//! beside ours in `report.md`. Units as in the paper: lin in cm, rot in degrees, N* in percent.

use crate::results::Module;

/// One row of a paper table: MAE, RMSE, MSD, then NMAE %, NRMSE %, dMSD (None for the SLAM row).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperRow {
    pub module: Module,
    pub lin: [f64; 3],
    pub lin_rel: Option<[f64; 3]>,
    pub rot: [f64; 3],
    pub rot_rel: Option<[f64; 3]>,
}

/// One of the paper's error tables.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperTable {
    /// "II", "III", "IV", "V" or "VII".
    pub table: &'static str,
    /// What the paper ran it on.
    pub track: &'static str,
    pub rows: &'static [PaperRow],
}

const fn row(
    module: Module,
    lin: [f64; 3],
    lin_rel: Option<[f64; 3]>,
    rot: [f64; 3],
    rot_rel: Option<[f64; 3]>,
) -> PaperRow {
    PaperRow { module, lin, lin_rel, rot, rot_rel }
}

use Module::{Ds, Dsml, Ml, Slam};

/// Table II: KITTI test track 1 (2011 09 26 drive 0117).
pub const TABLE_II: PaperTable = PaperTable {
    table: "II",
    track: "KITTI test track 1 (2011_09_26 drive 0117)",
    rows: &[
        row(Slam, [1.78, 2.38, -0.13], None, [0.043, 0.055, -0.004], None),
        row(Ds, [1.41, 1.94, 0.021], Some([79.28, 81.66, -0.109]), [0.041, 0.053, 0.041], Some([96.46, 96.67, 0.037])),
        row(
            Ml,
            [1.63, 2.18, 0.0004],
            Some([91.39, 91.74, -0.1296]),
            [0.039, 0.051, 0.039],
            Some([92.14, 91.63, 0.035]),
        ),
        row(
            Dsml,
            [1.39, 1.94, -0.085],
            Some([77.84, 81.80, -0.045]),
            [0.038, 0.049, 0.038],
            Some([91.27, 90.36, 0.034]),
        ),
    ],
};

/// Table III: KITTI test track 2 (2011 09 26 drive 0064).
pub const TABLE_III: PaperTable = PaperTable {
    table: "III",
    track: "KITTI test track 2 (2011_09_26 drive 0064)",
    rows: &[
        row(Slam, [1.43, 1.87, -0.298], None, [0.045, 0.06, -0.006], None),
        row(Ds, [1.29, 1.85, -0.072], Some([90.47, 98.86, -0.226]), [0.044, 0.059, 0.044], Some([98.31, 98.64, 0.038])),
        row(Ml, [1.38, 1.96, -0.130], Some([93.02, 92.49, -0.168]), [0.044, 0.07, 0.044], Some([92.17, 92.25, 0.038])),
        row(
            Dsml,
            [1.07, 1.51, -0.145],
            Some([74.87, 80.53, -0.153]),
            [0.041, 0.055, 0.041],
            Some([91.74, 91.97, 0.035]),
        ),
    ],
};

/// Table IV: KITTI test track 3 (2011 09 30 drive 0020).
pub const TABLE_IV: PaperTable = PaperTable {
    table: "IV",
    track: "KITTI test track 3 (2011_09_30 drive 0020)",
    rows: &[
        row(Slam, [2.01, 2.61, -1.166], None, [0.056, 0.083, -0.008], None),
        row(Ds, [1.87, 2.40, -0.383], Some([93.08, 92.11, -0.783]), [0.055, 0.082, 0.055], Some([99.65, 99.52, 0.047])),
        row(
            Ml,
            [1.75, 2.27, -0.382],
            Some([87.12, 86.85, -0.784]),
            [0.057, 0.083, 0.057],
            Some([102.01, 101.97, 0.049]),
        ),
        row(
            Dsml,
            [1.64, 2.15, -0.166],
            Some([82.02, 82.52, -1.0]),
            [0.056, 0.084, 0.056],
            Some([101.07, 101.59, 0.048]),
        ),
    ],
};

/// Table V: KITTI test track 4 (2011 09 29 drive 0004).
pub const TABLE_V: PaperTable = PaperTable {
    table: "V",
    track: "KITTI test track 4 (2011_09_29 drive 0004)",
    rows: &[
        row(Slam, [1.30, 1.62, 0.105], None, [0.036, 0.044, -0.004], None),
        row(Ds, [0.99, 1.25, 0.156], Some([76.29, 77.07, 0.051]), [0.034, 0.042, 0.034], Some([95.24, 95.83, 0.03])),
        row(Ml, [1.26, 1.57, 0.405], Some([96.95, 96.69, 0.3]), [0.031, 0.038, 0.031], Some([86.87, 87.37, 0.027])),
        row(Dsml, [0.89, 1.13, 0.125], Some([69.00, 69.69, 0.02]), [0.031, 0.038, 0.031], Some([87.23, 87.52, 0.027])),
    ],
};

/// Table VII: the Bordeaux circuit (validation).
pub const TABLE_VII: PaperTable = PaperTable {
    table: "VII",
    track: "Bordeaux circuit (IBEO Lux)",
    rows: &[
        row(Slam, [2.76, 3.87, -0.36], None, [0.063, 0.089, -0.006], None),
        row(Dsml, [2.44, 3.61, -0.72], Some([88.26, 93.20, 0.36]), [0.048, 0.071, 0.04], Some([76.47, 79.15, 0.034])),
    ],
};

/// The paper table of the `i`-th test track (0-based), if the paper has one.
pub fn test_table(i: usize) -> Option<&'static PaperTable> {
    [&TABLE_II, &TABLE_III, &TABLE_IV, &TABLE_V].get(i).copied()
}

/// Table VI: the selected parameters (inputs, hidden units λ, ensemble size ξ).
pub const TABLE_VI: [(Module, usize, usize, usize); 3] = [(Ds, 6, 4, 5), (Ml, 24, 9, 5), (Dsml, 30, 25, 5)];
