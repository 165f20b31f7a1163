//! The Freiburg `.relations` text (Kümmerle et al. 2009): `t1 t2 x y z roll pitch yaw` a line,
//! the relative pose of the scan at `t2` seen from the scan at `t1` (only x, y, yaw are used; a
//! non-zero z, roll or pitch is accepted and dropped, as the benchmark is planar). Stamps and
//! x, y, yaw must be plausible ([`crate::bounds`]).

use crate::text::rows;
use crate::{atomic, Error, Result};
use slamcorr_geom::{Pose2, Relation};
use std::path::Path;

const FIELDS: [&str; 8] = ["t1", "t2", "x", "y", "z", "roll", "pitch", "yaw"];

pub fn read_relations(path: &Path) -> Result<Vec<Relation>> {
    parse_relations(&crate::read_text(path)?, path)
}

pub fn parse_relations(text: &str, path: &Path) -> Result<Vec<Relation>> {
    let mut out = Vec::new();
    for row in rows(text, None) {
        let v = row.numbers(path, &FIELDS)?;
        let plausible = (|| {
            crate::bounds::check_stamp(v[0])?;
            crate::bounds::check_stamp(v[1])?;
            crate::bounds::check_xy_theta("relation", v[2], v[3], v[7])
        })();
        plausible.map_err(|msg| Error::line(path, row.line, msg))?;
        out.push(Relation { t1_s: v[0], t2_s: v[1], delta: Pose2::new(v[2], v[3], v[7]) });
    }
    if out.is_empty() {
        return Err(Error::file(path, "no relations: the file is empty"));
    }
    Ok(out)
}

pub fn write_relations(path: &Path, relations: &[Relation]) -> Result<()> {
    atomic::write_atomic(path, |w| {
        for r in relations {
            writeln!(w, "{} {} {} {} 0 0 0 {}", r.t1_s, r.t2_s, r.delta.x, r.delta.y, r.delta.theta)?;
        }
        Ok(())
    })
}
