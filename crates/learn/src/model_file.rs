//! The model file (docs/design.md §6): one self-describing, versioned file, loadable from Python
//! ([`Model::to_bytes`] describes it, [`Model::from_bytes`] reads it back). Bytes only: the CLI
//! reads and writes the file (atomically).

use crate::ensemble::Ensemble;
use crate::features::{FeatureSpec, Outputs, Scaler};
use crate::features::{Features, MlAxes};
use crate::guard::DriftGuard;
use crate::layout::{CandidateLayout, QuarterTurns};
use crate::mlp::{Mlp, MlpShape};
use crate::model::{Model, ModelKind, Predictor, TrainInfo};
use crate::pca::Pca;
use crate::{Error, Result};
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Format name in the header.
pub(crate) const FORMAT: &str = "slamcorr-correction-model";
/// Current format version (2: the out-of-fold `gain` tensor; 3: `spec.ml_frames`; 4:
/// `spec.ml_axes`; 5: the `checksum` tensor). Loading reads 2 to 5 (a version-2 file is a model
/// over one distribution, files before version 4 have map-axes ML features, files before
/// version 5 carry no checksum) and refuses any other.
pub(crate) const VERSION: u32 = 5;
/// The first version whose files carry the `checksum` tensor.
const FIRST_WITH_CHECKSUM: u32 = 5;
/// Name of the checksum tensor.
const CHECKSUM: &str = "checksum";

/// 64-bit FNV-1a (Fowler–Noll–Vo, offset basis 0xcbf29ce484222325, prime 0x100000001b3) over
/// `parts` in order: the model file's checksum ([`Model::to_bytes`]).
fn fnv1a64<'a>(parts: impl IntoIterator<Item = &'a [u8]>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for &b in part {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}
/// The oldest version loading still reads.
pub(crate) const OLDEST_READ: u32 = 2;

/// The JSON metadata of a model file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Header {
    pub format: String,
    pub version: u32,
    pub spec: FeatureSpec,
    pub inputs: usize,
    pub outputs: Outputs,
    pub kind: ModelKind,
    /// Ensemble size ξ and hidden units λ (0 for the baselines).
    pub members: usize,
    pub hidden: usize,
    /// Likelihood candidates D (0 without ML features).
    pub candidates: usize,
    pub layout: Option<CandidateLayout>,
    pub pca_variances: Vec<f64>,
    pub pca_explained: f64,
    /// Likelihoods below this count as 0 in the projection ([`Pca`]; absent: 0).
    #[serde(default)]
    pub pca_floor: f32,
    pub guard: DriftGuard,
    pub info: TrainInfo,
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

impl Model {
    /// Serialises to the bytes of a model file (deterministic: the same model gives the same
    /// bytes).
    ///
    /// It is a [safetensors](https://github.com/huggingface/safetensors) file: the tensors are
    /// the numbers (f32 weights and PCA basis, f64 scalers), and its `__metadata__` holds a single
    /// key, `slamcorr`, whose value is a JSON document: format name
    /// (`slamcorr-correction-model`) and version (5), feature spec, outputs, predictor kind and
    /// sizes, candidate layout, PCA variances and floor, drift guard, and provenance
    /// ([`TrainInfo`]). Tensors:
    ///
    /// | name | dtype | shape |
    /// |---|---|---|
    /// | `x_mean`, `x_std` | F64 | `[I]` |
    /// | `y_mean`, `y_std`, `train_mean_prediction`, `gain` | F64 | `[O]` |
    /// | `pca_mean` / `pca_basis` (ML features) | F32 | `[D]` / `[k, D]` |
    /// | `member{m}_w1`, `_b1`, `_w2`, `_b2` (ensemble) | F32 | `[I, λ]`, `[λ]`, `[λ, O]`, `[O]` |
    /// | `ridge_weights` (ridge) | F64 | `[O, I + 1]` (intercept last) |
    /// | `checksum` | U64 | `[1]` |
    ///
    /// `checksum` is the 64-bit FNV-1a hash of the UTF-8 bytes of the `slamcorr` metadata value
    /// followed by the data bytes of every other tensor in name order (Python:
    /// `sorted(names)`), so that a flipped bit anywhere in the numbers or the metadata is found
    /// on loading. Every number must be finite: a model with a NaN or infinite parameter is
    /// refused here (nothing is written) and on loading; the bytes are loaded back before they
    /// are returned, so a file this writes is a file [`Model::from_bytes`] accepts.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let no = self.outputs.count();
        let (members, hidden) = match &self.predictor {
            Predictor::Ensemble(e) => (e.members().len(), e.shape().hidden),
            _ => (0, 0),
        };
        let header = Header {
            format: FORMAT.into(),
            version: VERSION,
            spec: self.spec,
            inputs: self.spec.inputs(),
            outputs: self.outputs,
            kind: self.predictor.kind(),
            members,
            hidden,
            candidates: self.candidates(),
            layout: self.layout.clone(),
            pca_variances: self.pca.as_ref().map_or(vec![], |p| p.variances.clone()),
            pca_explained: self.pca.as_ref().map_or(0.0, |p| p.explained),
            pca_floor: self.pca.as_ref().map_or(0.0, |p| p.floor),
            guard: self.guard,
            info: self.info.clone(),
        };
        let ni = self.spec.inputs();
        let mut owned: Vec<(String, Dtype, Vec<usize>, Vec<u8>)> = vec![
            ("x_mean".into(), Dtype::F64, vec![ni], f64_bytes(&self.x_scaler.mean)),
            ("x_std".into(), Dtype::F64, vec![ni], f64_bytes(&self.x_scaler.std)),
            ("y_mean".into(), Dtype::F64, vec![no], f64_bytes(&self.y_scaler.mean)),
            ("y_std".into(), Dtype::F64, vec![no], f64_bytes(&self.y_scaler.std)),
            ("train_mean_prediction".into(), Dtype::F64, vec![no], f64_bytes(&self.train_mean_prediction)),
            ("gain".into(), Dtype::F64, vec![no], f64_bytes(&self.gain)),
        ];
        if let Some(p) = &self.pca {
            owned.push(("pca_mean".into(), Dtype::F32, vec![p.dim], f32_bytes(&p.mean)));
            owned.push(("pca_basis".into(), Dtype::F32, vec![p.k, p.dim], f32_bytes(&p.basis)));
        }
        match &self.predictor {
            Predictor::Ensemble(e) => {
                for (m, mlp) in e.members().iter().enumerate() {
                    let s = mlp.shape;
                    let (a, b, c) = (
                        s.hidden * s.inputs,
                        s.hidden * s.inputs + s.hidden,
                        s.hidden * s.inputs + s.hidden + s.outputs * s.hidden,
                    );
                    owned.push((
                        format!("member{m}_w1"),
                        Dtype::F32,
                        vec![s.inputs, s.hidden],
                        f32_bytes(&mlp.params()[..a]),
                    ));
                    owned.push((format!("member{m}_b1"), Dtype::F32, vec![s.hidden], f32_bytes(&mlp.params()[a..b])));
                    owned.push((
                        format!("member{m}_w2"),
                        Dtype::F32,
                        vec![s.hidden, s.outputs],
                        f32_bytes(&mlp.params()[b..c]),
                    ));
                    owned.push((format!("member{m}_b2"), Dtype::F32, vec![s.outputs], f32_bytes(&mlp.params()[c..])));
                }
            }
            Predictor::Ridge { weights } => {
                owned.push(("ridge_weights".into(), Dtype::F64, vec![no, ni + 1], f64_bytes(weights)))
            }
            Predictor::Bias => {}
        }
        if let Some((name, _, _, _)) = owned.iter().find(|(_, d, _, b)| !all_finite(*d, b)) {
            return Err(Error::Model(format!(
                "tensor {name} has a NaN or infinite value: refusing to write the model"
            )));
        }
        let json = serde_json::to_string(&header).map_err(|e| Error::Model(e.to_string()))?;
        owned.sort_by(|a, b| a.0.cmp(&b.0));
        let sum = fnv1a64(std::iter::once(json.as_bytes()).chain(owned.iter().map(|t| t.3.as_slice())));
        owned.push((CHECKSUM.into(), Dtype::U64, vec![1], sum.to_le_bytes().to_vec()));
        let views: Vec<(String, TensorView<'_>)> = owned
            .iter()
            .map(|(n, d, s, b)| {
                Ok((n.clone(), TensorView::new(*d, s.clone(), b).map_err(|e| Error::Model(format!("{n}: {e}")))?))
            })
            .collect::<Result<_>>()?;
        let meta = HashMap::from([("slamcorr".to_string(), json)]); // one key: deterministic order
        let bytes = safetensors::tensor::serialize(views, Some(meta)).map_err(|e| Error::Model(e.to_string()))?;
        Model::from_bytes(&bytes)
            .map_err(|e| Error::Model(format!("refusing to write a model that would not load back: {e}")))?;
        Ok(bytes)
    }

    /// Parses the bytes of a model file, checking the format, the version (2 to 5: a version-2
    /// file is a model over one distribution, files before version 4 have map-axes ML features,
    /// files from version 5 on must match their checksum), the shape of every tensor against the
    /// header and that every number is finite; [`Model::check_compatible`] then
    /// refuses a model for other features or another candidate layout.
    pub fn from_bytes(bytes: &[u8]) -> Result<Model> {
        let st = SafeTensors::deserialize(bytes)
            .map_err(|e| Error::Model(format!("not a readable safetensors file ({e}); truncated or not a model?")))?;
        let (_, meta) = SafeTensors::read_metadata(bytes).map_err(|e| Error::Model(e.to_string()))?;
        let json = meta.metadata().as_ref().and_then(|m| m.get("slamcorr")).ok_or_else(|| {
            Error::Model("no \"slamcorr\" metadata: a safetensors file, but not a slamcorr model".into())
        })?;
        let h: Header = serde_json::from_str(json).map_err(|e| Error::Model(format!("metadata: {e}")))?;
        if h.version >= FIRST_WITH_CHECKSUM {
            verify_checksum(&st, json)?;
        }
        if h.format != FORMAT {
            return Err(Error::Model(format!("format {:?}, expected {FORMAT:?}", h.format)));
        }
        if !(OLDEST_READ..=VERSION).contains(&h.version) {
            return Err(Error::Model(format!(
                "format version {} (this slamcorr reads versions {OLDEST_READ} to {VERSION})",
                h.version
            )));
        }
        if h.spec.features.uses_likelihoods() && !(1..=8).contains(&h.spec.ml_frames) {
            return Err(Error::Model(format!("spec.ml_frames = {} (expected 1 to 8)", h.spec.ml_frames)));
        }
        let (ni, no) = (h.spec.inputs(), h.outputs.count());
        if h.inputs != ni {
            return Err(Error::Model(format!("header says {} inputs, the feature spec gives {ni}", h.inputs)));
        }
        let get = |name: &str, dtype: Dtype, shape: &[usize]| -> Result<Vec<u8>> {
            let t = st.tensor(name).map_err(|_| Error::Model(format!("tensor {name} is missing")))?;
            if t.dtype() != dtype || t.shape() != shape {
                return Err(Error::Model(format!(
                    "tensor {name}: {:?} {:?}, expected {dtype:?} {shape:?}",
                    t.dtype(),
                    t.shape()
                )));
            }
            Ok(t.data().to_vec())
        };
        let not_finite = |name: &str, i: usize| Error::Model(format!("tensor {name}: value {i} is NaN or infinite"));
        let f64s = |name: &str, shape: &[usize]| -> Result<Vec<f64>> {
            let v: Vec<f64> = get(name, Dtype::F64, shape)?
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect();
            match v.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(not_finite(name, i)),
                None => Ok(v),
            }
        };
        let f32s = |name: &str, shape: &[usize]| -> Result<Vec<f32>> {
            let v: Vec<f32> = get(name, Dtype::F32, shape)?
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
                .collect();
            match v.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(not_finite(name, i)),
                None => Ok(v),
            }
        };
        if !(h.pca_explained.is_finite() && h.pca_variances.iter().all(|v| v.is_finite())) {
            return Err(Error::Model("pca_explained or pca_variances is NaN or infinite".into()));
        }
        let x_scaler = Scaler { mean: f64s("x_mean", &[ni])?, std: f64s("x_std", &[ni])? };
        let y_scaler = Scaler { mean: f64s("y_mean", &[no])?, std: f64s("y_std", &[no])? };
        if x_scaler.std.iter().chain(&y_scaler.std).any(|s| !(*s > 0.0 && s.is_finite())) {
            return Err(Error::Model("a scaler has a non-positive standard deviation".into()));
        }
        let train_mean_prediction = f64s("train_mean_prediction", &[no])?;
        let gain = f64s("gain", &[no])?;
        if gain.iter().any(|g| !(0.0..=1.0).contains(g)) {
            return Err(Error::Model(format!("gain {gain:?} outside [0, 1]")));
        }
        let pca = if h.spec.features.uses_likelihoods() {
            let layout =
                h.layout.as_ref().ok_or_else(|| Error::Model("ML features without a candidate layout".into()))?;
            if layout.len() != h.candidates
                || h.spec.k == 0
                || h.spec.k > h.candidates
                || h.pca_variances.len() != h.spec.k
            {
                return Err(Error::Model(format!(
                    "PCA of {} components over {} candidates (layout has {})",
                    h.spec.k,
                    h.candidates,
                    layout.len()
                )));
            }
            if !(h.pca_floor.is_finite() && h.pca_floor >= 0.0) {
                return Err(Error::Model(format!("pca_floor {} (expected a finite value ≥ 0)", h.pca_floor)));
            }
            if h.spec.ml_axes == MlAxes::Vehicle {
                QuarterTurns::new(layout).map_err(|e| Error::Model(e.to_string()))?;
            }
            let d = h.candidates;
            Some(Pca::from_parts(
                d,
                h.spec.k,
                f32s("pca_mean", &[d])?,
                f32s("pca_basis", &[h.spec.k, d])?,
                h.pca_variances.clone(),
                h.pca_explained,
                h.pca_floor,
            ))
        } else {
            None
        };
        let predictor = match h.kind {
            ModelKind::Bias => Predictor::Bias,
            ModelKind::Ridge => Predictor::Ridge { weights: f64s("ridge_weights", &[no, ni + 1])? },
            ModelKind::Ensemble => {
                if h.members == 0 || h.hidden == 0 || h.hidden > crate::kernels::MAX_HIDDEN {
                    return Err(Error::Model(format!("ensemble of {} × {} hidden units", h.members, h.hidden)));
                }
                let shape = MlpShape { inputs: ni, hidden: h.hidden, outputs: no };
                let mut members = Vec::with_capacity(h.members);
                for m in 0..h.members {
                    let mut params = f32s(&format!("member{m}_w1"), &[ni, h.hidden])?;
                    params.extend(f32s(&format!("member{m}_b1"), &[h.hidden])?);
                    params.extend(f32s(&format!("member{m}_w2"), &[h.hidden, no])?);
                    params.extend(f32s(&format!("member{m}_b2"), &[no])?);
                    members.push(Mlp::new(shape, params));
                }
                let reports = h.info.members.clone();
                Predictor::Ensemble(Ensemble::new(members, reports))
            }
        };
        h.guard.validate().map_err(Error::Model)?;
        Ok(Model {
            spec: h.spec,
            outputs: h.outputs,
            layout: h.layout,
            pca,
            x_scaler,
            y_scaler,
            predictor,
            guard: h.guard,
            train_mean_prediction,
            gain,
            info: h.info,
        })
    }
}

/// Whether every value of a little-endian F32 or F64 tensor is finite (other dtypes: true).
fn all_finite(dtype: Dtype, bytes: &[u8]) -> bool {
    match dtype {
        Dtype::F32 => bytes.chunks_exact(4).all(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")).is_finite()),
        Dtype::F64 => bytes.chunks_exact(8).all(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")).is_finite()),
        _ => true,
    }
}

/// Checks the `checksum` tensor against the metadata `json` and the other tensors.
fn verify_checksum(st: &SafeTensors<'_>, json: &str) -> Result<()> {
    let stored = st
        .tensor(CHECKSUM)
        .ok()
        .filter(|t| t.dtype() == Dtype::U64 && t.shape() == [1])
        .and_then(|t| t.data().try_into().ok().map(u64::from_le_bytes))
        .ok_or_else(|| Error::Model(format!("the {CHECKSUM} tensor (U64 [1]) is missing or malformed")))?;
    let mut names: Vec<&str> = st.names().into_iter().filter(|n| *n != CHECKSUM).collect();
    names.sort_unstable();
    let tensors: Vec<TensorView<'_>> = names.iter().filter_map(|n| st.tensor(n).ok()).collect();
    let computed = fnv1a64(std::iter::once(json.as_bytes()).chain(tensors.iter().map(|t| t.data())));
    // A fuzzing build (`cargo fuzz` sets `--cfg fuzzing`) takes any checksum, or mutated files
    // would never get past it to the checks behind it.
    if computed != stored && !cfg!(fuzzing) {
        return Err(Error::Model(format!(
            "checksum mismatch (stored {stored:016x}, computed {computed:016x}): the file is corrupt; \
             copy it again or retrain"
        )));
    }
    Ok(())
}

impl Model {
    /// Refuses to use the model on data of other features or another candidate layout.
    pub fn check_compatible(&self, features: Features, layout: Option<&CandidateLayout>) -> Result<()> {
        if features != self.spec.features {
            return Err(Error::Model(format!(
                "this model was trained on {} features; it cannot correct with {} features",
                self.spec.features, features
            )));
        }
        if self.spec.features.uses_likelihoods() {
            match (self.layout.as_ref(), layout) {
                (Some(mine), Some(theirs)) if mine == theirs => {}
                (Some(mine), Some(theirs)) => {
                    return Err(Error::Model(format!(
                        "candidate layout differs: the model has {} positions × {} headings ({:?}, {} m, {:.4}°), the run {} × {} ({:?}, {} m, {:.4}°)",
                        mine.positions.len(),
                        mine.headings.len(),
                        mine.order,
                        mine.position_step_m,
                        mine.heading_step_rad.to_degrees(),
                        theirs.positions.len(),
                        theirs.headings.len(),
                        theirs.order,
                        theirs.position_step_m,
                        theirs.heading_step_rad.to_degrees()
                    )))
                }
                _ => return Err(Error::Model("the run does not describe its candidate layout".into())),
            }
        }
        Ok(())
    }
}
