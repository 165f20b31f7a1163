//! `slamcorr.Model`, `slamcorr.Corrector` and `slamcorr.correct`: a model file written by
//! `slamcorr train` (`learn::Model`), applied online one frame at a time (`learn::Corrector`) or
//! to a whole run as `slamcorr correct` applies it (paper eq. 3, docs/design.md §3, §6).

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use slamcorr_geom::Likelihoods;
use slamcorr_learn::{self as learn, Features, Frame};

use crate::arrays::{checked, require_finite, values, Dim, PoseTuple};
use crate::error::{bad, to_py};
use crate::trajectory::Trajectory;

/// A correction model (+dS, +ML, +dSML or a baseline).
#[pyclass(module = "slamcorr", frozen)]
pub struct Model {
    model: learn::Model,
    path: String,
}

#[pymethods]
impl Model {
    /// Reads and checks a model file written by `slamcorr train`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Model> {
        let model = py.detach(|| slamcorr_pipeline::model_files::load_model(&path)).map_err(to_py)?;
        Ok(Model { model, path: path.display().to_string() })
    }

    /// `ds`, `ml` or `dsml`.
    #[getter]
    fn features(&self) -> String {
        self.model.spec.features.to_string()
    }

    /// The number of likelihoods per frame an ML model takes (0 for dS).
    #[getter]
    fn candidates(&self) -> usize {
        if self.model.spec.features.uses_likelihoods() {
            self.model.candidates()
        } else {
            0
        }
    }

    fn __repr__(&self) -> String {
        format!("Model({}, {})", self.model.spec.features, self.path)
    }
}

/// The online corrector: push each raw SLAM pose as it comes (with its likelihoods for ML
/// models), get the corrected pose; the same poses as `correct`, bit for bit.
#[pyclass(module = "slamcorr")]
pub struct Corrector {
    corrector: learn::Corrector,
}

/// The likelihoods of one frame: a float32 array of shape (candidates,), finite.
fn frame_likelihoods<'py>(obj: &Bound<'py, PyAny>) -> PyResult<numpy::PyReadonlyArrayDyn<'py, f32>> {
    let a = checked::<f32>(obj, "likelihoods", "float32", &[Dim::Any])?;
    require_finite(values(&a, "likelihoods")?, 1, "likelihoods")?;
    Ok(a)
}

#[pymethods]
impl Corrector {
    #[new]
    fn py_new(model: &Model) -> Corrector {
        Corrector { corrector: learn::Corrector::new(model.model.clone()) }
    }

    /// Corrects the next frame: `pose` its raw SLAM pose (x, y, theta), `likelihoods` its
    /// distribution (float32, ML models). Returns the corrected pose and the ensemble's spread of
    /// the correction (x, y, theta; zero for the first frames, which are not corrected). A bad
    /// frame raises ValueError and leaves the corrector as it was.
    #[pyo3(signature = (pose, likelihoods=None))]
    fn push(
        &mut self,
        pose: &Bound<'_, PyAny>,
        likelihoods: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(PoseTuple, PoseTuple)> {
        let pose = crate::arrays::pose(pose, "pose")?;
        let array = likelihoods.filter(|l| !l.is_none()).map(frame_likelihoods).transpose()?;
        let likelihoods = match &array {
            Some(a) => Some(values(a, "likelihoods")?),
            None => None,
        };
        let out = self.corrector.push(Frame { pose, likelihoods }).map_err(to_py)?;
        let (p, u) = (out.pose, out.uncertainty);
        Ok(((p.x, p.y, p.theta), (u.x, u.y, u.theta)))
    }

    /// Frames pushed so far.
    #[getter]
    fn frames(&self) -> usize {
        self.corrector.frames()
    }
}

/// Corrects a whole raw trajectory as `slamcorr correct` does: the corrected trajectory (one pose
/// per input pose, the same stamps) and the spread, an (n, 4) float64 array with a row `stamp,
/// x, y, theta` per corrected frame (the lines of `correct --spread`). ML models need the
/// likelihoods, a (frames, candidates) float32 array in the model's candidate order (`Slam.run`'s).
#[pyfunction]
#[pyo3(signature = (model, trajectory, likelihoods=None))]
pub fn correct<'py>(
    py: Python<'py>,
    model: &Model,
    trajectory: &Trajectory,
    likelihoods: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Trajectory, Bound<'py, PyArray2<f64>>)> {
    let m = &model.model;
    let est = &trajectory.inner;
    let likelihoods = match likelihoods.filter(|l| !l.is_none()) {
        Some(obj) => {
            let a = checked::<f32>(obj, "likelihoods", "float32", &[Dim::Is(est.len()), Dim::Any])?;
            let v = values(&a, "likelihoods")?;
            require_finite(v, a.shape()[1], "likelihoods")?;
            Some(Likelihoods { candidates: a.shape()[1], values: v.to_vec() })
        }
        None => None,
    };
    // As `slamcorr correct`: the data offers dS always, ML with likelihoods. An array carries no
    // layout of its own: its columns are the model's candidates (their count is checked).
    let offered =
        if m.spec.features.uses_likelihoods() && likelihoods.is_some() { m.spec.features } else { Features::DS };
    m.check_compatible(offered, m.layout.as_ref())
        .map_err(|e| bad(format!("{}: {e} (input {})", model.path, trajectory.name)))?;
    let name = trajectory.name.clone();
    let out =
        py.detach(|| learn::correct(m, &name, est.poses(), likelihoods.as_ref())).map_err(|e| bad(e.to_string()))?;
    if let Some(t) = out.iter().position(|c| !c.pose.is_finite()) {
        return Err(bad(format!(
            "{}: the correction of frame {t} is not finite (model {})",
            trajectory.name, model.path
        )));
    }
    let corrected = slamcorr_geom::Trajectory::new(est.stamps().to_vec(), out.iter().map(|c| c.pose).collect());
    let spread: Vec<f64> = est
        .stamps()
        .iter()
        .zip(&out)
        .filter(|(_, c)| c.corrected)
        .flat_map(|(&t, c)| [t, c.uncertainty.x, c.uncertainty.y, c.uncertainty.theta])
        .collect();
    let rows = spread.len() / 4;
    let spread = PyArray1::from_vec(py, spread).reshape([rows, 4])?;
    Ok((Trajectory::new(corrected, trajectory.stamped, format!("{} corrected", trajectory.name)), spread))
}
