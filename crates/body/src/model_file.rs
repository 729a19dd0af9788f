//! The binary body-model file written by tools/body_model/convert_anny.py.
//!
//! Little-endian throughout:
//! ```text
//! "GGBODY\0\0"
//! u32 format_version, meta_len, n_vertices (V), n_faces (F), n_joints (J), n_components (K)
//! meta JSON, meta_len bytes (source, training set, explained variance, joint names, ...)
//! u32  faces[F][3]
//! f32  mean[(V + J) * 3]            vertices then joints, interleaved xyz, metres
//! f32  std[K]                       standard deviation of each component
//! f32  component_scale[K]           int16 -> unit-vector scale per component
//! i16  components[K][(V + J) * 3]   unit components, quantised
//! u8   part[V]                      BodyPart index per vertex
//! u16  arm_weight_left[V]           LBS weight of the left arm chain, / 65535
//! u16  arm_weight_right[V]
//! f32  training_coefficients[N][K]  N = meta.training_bodies, in standard deviations
//! ```

use crate::BodyError;
use serde::Deserialize;

pub const MAGIC: &[u8; 8] = b"GGBODY\0\0";
pub const FORMAT_VERSION: u32 = 1;

#[derive(Clone, Debug, Deserialize)]
pub struct ModelMeta {
    pub source: String,
    pub training_bodies: usize,
    pub components: usize,
    pub explained_variance: Vec<f64>,
    pub max_reconstruction_error_mm: f64,
    pub joints: Vec<String>,
    pub parts: Vec<String>,
    #[serde(default)]
    pub age_range_years: Vec<f64>,
}

pub struct RawModel {
    pub meta: ModelMeta,
    pub faces: Vec<[u32; 3]>,
    pub n_vertices: usize,
    pub n_joints: usize,
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
    pub components: Vec<f32>,
    pub parts: Vec<u8>,
    pub arm_weights: [Vec<f32>; 2],
    pub training: Vec<f32>,
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], BodyError> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| {
                BodyError::Model(format!(
                    "file truncated: need {n} bytes at offset {}, have {}",
                    self.at,
                    self.bytes.len()
                ))
            })?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u32s(&mut self, n: usize) -> Result<Vec<u32>, BodyError> {
        Ok(self
            .take(n * 4)?
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect())
    }
    fn f32s(&mut self, n: usize) -> Result<Vec<f32>, BodyError> {
        Ok(self
            .take(n * 4)?
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect())
    }
    fn i16s(&mut self, n: usize) -> Result<Vec<i16>, BodyError> {
        Ok(self
            .take(n * 2)?
            .chunks_exact(2)
            .map(|c| i16::from_le_bytes(c.try_into().unwrap()))
            .collect())
    }
    fn u16s(&mut self, n: usize) -> Result<Vec<u16>, BodyError> {
        Ok(self
            .take(n * 2)?
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes(c.try_into().unwrap()))
            .collect())
    }
}

pub fn parse(bytes: &[u8]) -> Result<RawModel, BodyError> {
    let mut r = Reader { bytes, at: 0 };
    if r.take(8)? != MAGIC {
        return Err(BodyError::Model(
            "not a garmentgen body model (bad magic)".into(),
        ));
    }
    let h = r.u32s(6)?;
    let (version, meta_len, nv, nf, nj, k) = (
        h[0],
        h[1] as usize,
        h[2] as usize,
        h[3] as usize,
        h[4] as usize,
        h[5] as usize,
    );
    if version != FORMAT_VERSION {
        return Err(BodyError::Model(format!(
            "format version {version}, this build reads {FORMAT_VERSION}"
        )));
    }
    let meta: ModelMeta = serde_json::from_slice(r.take(meta_len)?)
        .map_err(|e| BodyError::Model(format!("bad metadata: {e}")))?;
    if meta.components != k || meta.joints.len() != nj {
        return Err(BodyError::Model(
            "metadata disagrees with the header".into(),
        ));
    }
    let faces_flat = r.u32s(nf * 3)?;
    if faces_flat.iter().any(|&i| i as usize >= nv) {
        return Err(BodyError::Model("face index out of range".into()));
    }
    let faces = faces_flat
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let m = (nv + nj) * 3;
    let mean = r.f32s(m)?;
    let std = r.f32s(k)?;
    let scale = r.f32s(k)?;
    let q = r.i16s(k * m)?;
    let components = q
        .iter()
        .enumerate()
        .map(|(i, &v)| v as f32 * scale[i / m])
        .collect();
    let parts = r.take(nv)?.to_vec();
    if parts.iter().any(|&p| p as usize >= meta.parts.len()) {
        return Err(BodyError::Model("part index out of range".into()));
    }
    let left = r
        .u16s(nv)?
        .into_iter()
        .map(|w| w as f32 / 65535.0)
        .collect();
    let right = r
        .u16s(nv)?
        .into_iter()
        .map(|w| w as f32 / 65535.0)
        .collect();
    let training = r.f32s(meta.training_bodies * k)?;
    if r.at != bytes.len() {
        return Err(BodyError::Model(format!(
            "{} trailing bytes",
            bytes.len() - r.at
        )));
    }
    if mean
        .iter()
        .chain(&std)
        .chain(&training)
        .any(|x| !x.is_finite())
    {
        return Err(BodyError::Model("non-finite numbers".into()));
    }
    Ok(RawModel {
        meta,
        faces,
        n_vertices: nv,
        n_joints: nj,
        mean,
        std,
        components,
        parts,
        arm_weights: [left, right],
        training,
    })
}
