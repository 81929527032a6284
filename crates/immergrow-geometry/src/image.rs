//! Voxel images: 3D scalar fields on a regular grid with a voxel-to-world affine.
//!
//! Medical images (CT, MRI, micro-CT) enter the immersed pipeline as a [`VoxelImage`],
//! read from NIfTI-1 files ([`read_nifti`], `.nii` and `.nii.gz`) or from headerless
//! raw volumes ([`read_raw`]), and are turned into level sets elsewhere.
//!
//! # Conventions
//! * Voxel `(i, j, k)` stores its value at `data[i + nx * (j + ny * k)]` (x fastest), the
//!   NIfTI and raw-volume storage order.
//! * Values are located at voxel **centres**: the centre of voxel `(i, j, k)` is at world
//!   point `A * [i, j, k, 1]`, with `A` the 3x4 voxel-to-world affine. A voxel covers the
//!   continuous index range `[i - 1/2, i + 1/2]` along each axis.
//! * World units are whatever the source uses (millimetres for typical NIfTI files).
//!   NIfTI world coordinates are RAS+ (+x = Right, +y = Anterior, +z = Superior, as in
//!   the NIfTI-1 specification); they are kept exactly as stored in the file: no axis is
//!   flipped or reordered (in particular no conversion to DICOM's LPS+).
//! * Sample values are `f32`; intensity scaling from the file (`scl_slope`, `scl_inter`)
//!   has already been applied.

mod io;
mod nifti;
mod raw;
#[cfg(test)]
mod test_util;

pub use nifti::{read_nifti, write_nifti};
pub use raw::{read_raw, Endian, RawLayout, RawType};

use nalgebra::{Matrix3, Vector3};
use std::path::PathBuf;

/// Errors from building, reading or writing voxel images.
///
/// Every variant that concerns a file carries its path, and its message starts with it.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// An operating-system I/O error while reading or writing `path`.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file being read or written.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file starts with the gzip magic bytes but its stream cannot be decompressed.
    #[error("{}: corrupt gzip stream: {source}", path.display())]
    Decompress {
        /// The compressed file.
        path: PathBuf,
        /// The decoder's error.
        source: std::io::Error,
    },
    /// The file (after decompression, if gzipped) is shorter than its header or layout needs.
    #[error("{}: truncated: {what} ({expected} bytes), file has {actual} bytes", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// What the expected size is made of, e.g. "header says 64x64x64 voxels of 2 bytes at offset 352".
        what: String,
        /// Bytes needed.
        expected: u64,
        /// Bytes present.
        actual: u64,
    },
    /// A raw volume is longer than its layout says (raw sizes must match exactly).
    #[error("{}: size mismatch: {what} ({expected} bytes), file has {actual} bytes", path.display())]
    SizeMismatch {
        /// The file.
        path: PathBuf,
        /// What the expected size is made of.
        what: String,
        /// Bytes expected.
        expected: u64,
        /// Bytes present.
        actual: u64,
    },
    /// The NIfTI `datatype` code is not one of uint8, int8, int16, uint16, int32, uint32,
    /// float32, float64.
    #[error("{}: unsupported NIfTI datatype code {code} ({}); supported: uint8, int8, int16, uint16, int32, uint32, float32, float64", path.display(), nifti::datatype_name(*code))]
    UnsupportedDataType {
        /// The file.
        path: PathBuf,
        /// The `datatype` field (header offset 70).
        code: i16,
    },
    /// The NIfTI header is malformed or describes something this reader does not support.
    #[error("{}: bad NIfTI header: {reason}", path.display())]
    BadHeader {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Invalid arguments: dims, spacing, affine or data length (the reason names the file
    /// when there is one).
    #[error("invalid image: {reason}")]
    Invalid {
        /// What is wrong.
        reason: String,
    },
    /// A string that names no [`RawType`].
    #[error("unknown raw data type {value:?}: expected one of u8, i8, u16, i16, u32, i32, f32, f64 (or uint8, int8, uint16, int16, uint32, int32, float32, float64)")]
    UnknownRawType {
        /// The rejected string.
        value: String,
    },
}

fn invalid(reason: impl Into<String>) -> ImageError {
    ImageError::Invalid { reason: reason.into() }
}

/// A 3D scalar image. Voxel `(i, j, k)` has value `data[i + nx * (j + ny * k)]`.
///
/// World coordinates of the voxel centre are `x = A * [i, j, k, 1]`, with `A` the 3x4
/// voxel-to-world affine (for NIfTI input: the sform, else the qform, else
/// `diag(pixdim)`); units are the file's (mm for typical NIfTI), axes as in the file
/// (RAS+ for NIfTI). See the [module documentation](self) for all conventions.
#[derive(Debug, Clone, PartialEq)]
pub struct VoxelImage {
    dims: [usize; 3],
    affine: [[f64; 4]; 3],
    /// World-to-voxel affine, the inverse of `affine` (a function of it, so equality is unaffected).
    inverse: [[f64; 4]; 3],
    data: Vec<f32>,
}

impl VoxelImage {
    /// An axis-aligned image: voxel `(i, j, k)` centred at `origin + (i*sx, j*sy, k*sz)`.
    ///
    /// `spacing` (voxel edge lengths, world units) must be positive and finite, `origin`
    /// (centre of voxel `(0,0,0)`, world units) finite, every dim at least 1 and
    /// `data.len() == nx*ny*nz`; otherwise [`ImageError::Invalid`].
    pub fn new(dims: [usize; 3], spacing: [f64; 3], origin: [f64; 3], data: Vec<f32>) -> Result<Self, ImageError> {
        Self::with_affine(dims, axis_aligned_affine(spacing, origin)?, data)
    }

    /// An image with a general voxel-to-world affine (rows of the 3x4 matrix `A`, world
    /// point `= A * [i, j, k, 1]`, world units).
    ///
    /// The affine must be finite and invertible, every dim at least 1 and
    /// `data.len() == nx*ny*nz`; otherwise [`ImageError::Invalid`].
    pub fn with_affine(dims: [usize; 3], affine: [[f64; 4]; 3], data: Vec<f32>) -> Result<Self, ImageError> {
        let len = voxel_count(dims)?;
        if data.len() != len {
            return Err(invalid(format!(
                "dims {}x{}x{} need {len} values, data has {}",
                dims[0],
                dims[1],
                dims[2],
                data.len()
            )));
        }
        let inverse = invert_affine(&affine)?;
        Ok(Self {
            dims,
            affine,
            inverse,
            data,
        })
    }

    /// An axis-aligned image (as [`VoxelImage::new`]) with voxel values `f(x)`, `x` the
    /// world coordinates of each voxel centre.
    pub fn from_fn(
        dims: [usize; 3],
        spacing: [f64; 3],
        origin: [f64; 3],
        f: impl Fn([f64; 3]) -> f32,
    ) -> Result<Self, ImageError> {
        let len = voxel_count(dims)?;
        let affine = axis_aligned_affine(spacing, origin)?;
        let inverse = invert_affine(&affine)?;
        let mut image = Self {
            dims,
            affine,
            inverse,
            data: Vec::with_capacity(len),
        };
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let x = image.world_of_voxel([i as f64, j as f64, k as f64]);
                    image.data.push(f(x));
                }
            }
        }
        Ok(image)
    }

    /// Number of voxels along the i, j, k axes.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The 3x4 voxel-to-world affine (rows), world units per voxel index.
    pub fn affine(&self) -> &[[f64; 4]; 3] {
        &self.affine
    }

    /// Voxel values, x fastest: `data[i + nx * (j + ny * k)]`.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// Voxel edge lengths along i, j, k in world units: the column norms of the affine's
    /// 3x3 part.
    pub fn spacing(&self) -> [f64; 3] {
        let a = &self.affine;
        std::array::from_fn(|c| (a[0][c].powi(2) + a[1][c].powi(2) + a[2][c].powi(2)).sqrt())
    }

    /// Value of voxel `ijk`, `None` if any index is out of range.
    pub fn value(&self, ijk: [usize; 3]) -> Option<f32> {
        let [nx, ny, nz] = self.dims;
        let [i, j, k] = ijk;
        if i < nx && j < ny && k < nz {
            Some(self.data[i + nx * (j + ny * k)])
        } else {
            None
        }
    }

    /// World point of the continuous voxel index `ijk` (integers are voxel centres).
    pub fn world_of_voxel(&self, ijk: [f64; 3]) -> [f64; 3] {
        apply_affine(&self.affine, ijk)
    }

    /// Continuous voxel index of the world point `x` (inverse of
    /// [`VoxelImage::world_of_voxel`]).
    pub fn voxel_of_world(&self, x: [f64; 3]) -> [f64; 3] {
        apply_affine(&self.inverse, x)
    }

    /// Trilinear interpolation between voxel centres at world point `x`.
    ///
    /// Returns `None` outside the image's extent (voxel centres extended by half a voxel
    /// along each axis, with a slack of 1e-9 voxel for round-off) or for non-finite `x`.
    /// Between the outermost centres and the extent's boundary the index is clamped to the
    /// last centre, i.e. the nearest boundary value is used along that axis.
    pub fn sample(&self, x: [f64; 3]) -> Option<f64> {
        const SLACK: f64 = 1e-9;
        let p = self.voxel_of_world(x);
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        let mut t = [0.0f64; 3];
        for d in 0..3 {
            let last = self.dims[d] - 1;
            let inside = p[d] >= -0.5 - SLACK && p[d] <= last as f64 + 0.5 + SLACK;
            if !inside {
                return None; // also rejects NaN
            }
            let c = p[d].clamp(0.0, last as f64);
            lo[d] = (c.floor() as usize).min(last.saturating_sub(1));
            hi[d] = (lo[d] + 1).min(last);
            t[d] = c - lo[d] as f64;
        }
        let mut sum = 0.0;
        for corner in 0..8 {
            let pick = |d: usize| corner >> d & 1 == 1;
            let ijk: [usize; 3] = std::array::from_fn(|d| if pick(d) { hi[d] } else { lo[d] });
            let w: f64 = (0..3).map(|d| if pick(d) { t[d] } else { 1.0 - t[d] }).product();
            if w != 0.0 {
                sum += w * f64::from(self.value(ijk)?);
            }
        }
        Some(sum)
    }

    /// World-space axis-aligned bounding box `(min, max)` of the image's extent: the box
    /// spanned by the voxel centres extended by half a voxel, mapped through the affine.
    pub fn bounding_box(&self) -> ([f64; 3], [f64; 3]) {
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        for corner in 0..8 {
            let ijk: [f64; 3] = std::array::from_fn(|d| {
                if corner >> d & 1 == 1 {
                    self.dims[d] as f64 - 0.5
                } else {
                    -0.5
                }
            });
            let x = self.world_of_voxel(ijk);
            for d in 0..3 {
                min[d] = min[d].min(x[d]);
                max[d] = max[d].max(x[d]);
            }
        }
        (min, max)
    }
}

/// Number of voxels, checking every dim is at least 1 and the product fits in `usize`.
fn voxel_count(dims: [usize; 3]) -> Result<usize, ImageError> {
    if dims.contains(&0) {
        return Err(invalid(format!(
            "dims {}x{}x{}: every dimension must be at least 1",
            dims[0], dims[1], dims[2]
        )));
    }
    dims.iter()
        .try_fold(1usize, |acc, &n| acc.checked_mul(n))
        .ok_or_else(|| invalid(format!("dims {dims:?}: voxel count overflows")))
}

/// Diagonal affine with the given spacing and origin (centre of voxel (0,0,0)).
fn axis_aligned_affine(spacing: [f64; 3], origin: [f64; 3]) -> Result<[[f64; 4]; 3], ImageError> {
    if spacing.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(invalid(format!("non-positive or non-finite spacing {spacing:?}")));
    }
    if origin.iter().any(|o| !o.is_finite()) {
        return Err(invalid(format!("non-finite origin {origin:?}")));
    }
    Ok(std::array::from_fn(|r| {
        let mut row = [0.0; 4];
        row[r] = spacing[r];
        row[3] = origin[r];
        row
    }))
}

/// Inverse of a 3x4 affine; errors if non-finite, a column is zero, or nearly singular.
fn invert_affine(affine: &[[f64; 4]; 3]) -> Result<[[f64; 4]; 3], ImageError> {
    if affine.iter().flatten().any(|v| !v.is_finite()) {
        return Err(invalid(format!("non-finite affine {affine:?}")));
    }
    let m = Matrix3::from_fn(|r, c| affine[r][c]);
    let norms: [f64; 3] = std::array::from_fn(|c| m.column(c).norm());
    if let Some(c) = norms.iter().position(|n| *n <= 0.0) {
        return Err(invalid(format!(
            "non-positive spacing: column {c} of the affine {affine:?} is zero"
        )));
    }
    let scale = norms[0] * norms[1] * norms[2];
    let inv = match m.try_inverse() {
        Some(inv) if m.determinant().abs() > 1e-12 * scale => inv,
        _ => return Err(invalid(format!("singular affine {affine:?}"))),
    };
    let t = -(inv * Vector3::new(affine[0][3], affine[1][3], affine[2][3]));
    Ok(std::array::from_fn(|r| [inv[(r, 0)], inv[(r, 1)], inv[(r, 2)], t[r]]))
}

fn apply_affine(a: &[[f64; 4]; 3], p: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| a[r][0] * p[0] + a[r][1] * p[1] + a[r][2] * p[2] + a[r][3])
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    /// A rotated, anisotropic, offset affine (rotation about z by 30 degrees, then about x).
    fn oblique_affine() -> [[f64; 4]; 3] {
        let (s, c) = 30f64.to_radians().sin_cos();
        let (s2, c2) = 20f64.to_radians().sin_cos();
        let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, c2, -s2, 0.0, s2, c2);
        let m = rx * rz * Matrix3::from_diagonal(&Vector3::new(0.7, 1.3, 2.1));
        let t = [-12.0, 4.5, 30.25];
        std::array::from_fn(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)], t[r]])
    }

    fn linear_image(affine: [[f64; 4]; 3], dims: [usize; 3], a: f64, b: [f64; 3]) -> VoxelImage {
        let mut data = Vec::new();
        let proto = VoxelImage::with_affine(dims, affine, vec![0.0; voxel_count(dims).unwrap()]).unwrap();
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let x = proto.world_of_voxel([i as f64, j as f64, k as f64]);
                    data.push((a + b[0] * x[0] + b[1] * x[1] + b[2] * x[2]) as f32);
                }
            }
        }
        VoxelImage::with_affine(dims, affine, data).unwrap()
    }

    #[test]
    fn new_places_voxel_centres_at_origin_plus_index_times_spacing() {
        let img = VoxelImage::new([2, 3, 4], [0.5, 1.0, 2.5], [10.0, -3.0, 7.0], vec![0.0; 24]).unwrap();
        assert_eq!(img.world_of_voxel([1.0, 2.0, 3.0]), [10.5, -1.0, 14.5]);
        let ijk = img.voxel_of_world([10.5, -1.0, 14.5]);
        for (got, want) in ijk.into_iter().zip([1.0, 2.0, 3.0]) {
            assert_relative_eq!(got, want, epsilon = 1e-12);
        }
        assert_eq!(img.spacing(), [0.5, 1.0, 2.5]);
    }

    #[test]
    fn constructors_reject_bad_dims_spacing_data_length_and_singular_affines() {
        let bad = [
            VoxelImage::new([2, 2, 2], [1.0, 0.0, 1.0], [0.0; 3], vec![0.0; 8]),
            VoxelImage::new([2, 2, 2], [1.0, -1.0, 1.0], [0.0; 3], vec![0.0; 8]),
            VoxelImage::new([2, 2, 2], [1.0, f64::NAN, 1.0], [0.0; 3], vec![0.0; 8]),
            VoxelImage::new([2, 2, 2], [1.0; 3], [0.0; 3], vec![0.0; 7]),
            VoxelImage::new([2, 0, 2], [1.0; 3], [0.0; 3], vec![]),
            VoxelImage::with_affine(
                [2, 2, 2],
                [[1.0, 1.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
                vec![0.0; 8],
            ),
            VoxelImage::from_fn([usize::MAX, 2, 2], [1.0; 3], [0.0; 3], |_| 0.0),
        ];
        for result in bad {
            assert!(matches!(result, Err(ImageError::Invalid { .. })), "{result:?}");
        }
    }

    #[test]
    fn from_fn_evaluates_at_voxel_centres_in_storage_order() {
        let img = VoxelImage::from_fn([3, 2, 2], [1.0, 2.0, 3.0], [1.0, 0.0, 0.0], |x| {
            (x[0] + 10.0 * x[1] + 100.0 * x[2]) as f32
        })
        .unwrap();
        assert_eq!(img.value([2, 1, 1]), Some(3.0 + 20.0 + 300.0));
        assert_eq!(img.data()[2 + 3 * (1 + 2)], 323.0);
        assert_eq!(img.value([3, 0, 0]), None);
    }

    #[test]
    fn bounding_box_is_centres_extended_by_half_a_voxel() {
        let img = VoxelImage::new([4, 2, 1], [1.0, 2.0, 3.0], [0.0, 10.0, -1.0], vec![0.0; 8]).unwrap();
        let (lo, hi) = img.bounding_box();
        assert_eq!(lo, [-0.5, 9.0, -2.5]);
        assert_eq!(hi, [3.5, 13.0, 0.5]);
    }

    #[test]
    fn sample_is_none_outside_the_extent_and_clamps_in_the_half_voxel_rim() {
        let img = VoxelImage::new([2, 1, 1], [1.0; 3], [0.0; 3], vec![1.0, 3.0]).unwrap();
        assert_eq!(img.sample([0.5, 0.0, 0.0]), Some(2.0));
        assert_eq!(img.sample([-0.4, 0.3, -0.2]), Some(1.0));
        assert_eq!(img.sample([1.5, 0.0, 0.0]), Some(3.0));
        assert_eq!(img.sample([1.51, 0.0, 0.0]), None);
        assert_eq!(img.sample([0.0, 0.6, 0.0]), None);
        assert_eq!(img.sample([f64::NAN, 0.0, 0.0]), None);
    }

    #[test]
    fn sample_honours_anisotropic_spacing_and_origin() {
        let img = VoxelImage::from_fn([5, 4, 3], [0.5, 2.0, 3.0], [-7.0, 1.0, 100.0], |x| {
            (x[0] * 2.0 - x[2]) as f32
        })
        .unwrap();
        let x = img.world_of_voxel([2.25, 1.5, 0.75]);
        assert_relative_eq!(x[0], -7.0 + 2.25 * 0.5);
        assert_relative_eq!(x[2], 100.0 + 0.75 * 3.0);
        assert_relative_eq!(img.sample(x).unwrap(), 2.0 * x[0] - x[2], epsilon = 1e-4);
        let back = img.voxel_of_world(x);
        assert_relative_eq!(back[1], 1.5, epsilon = 1e-12);
    }

    proptest! {
        #[test]
        fn sample_reproduces_fields_linear_in_world_coordinates(
            a in -10.0..10.0f64,
            b in prop::array::uniform3(-3.0..3.0f64),
            u in prop::array::uniform3(0.0..1.0f64),
            oblique in any::<bool>(),
        ) {
            let dims = [6, 4, 5];
            let affine = if oblique {
                oblique_affine()
            } else {
                axis_aligned_affine([0.3, 1.7, 0.9], [5.0, -2.0, 0.5]).unwrap()
            };
            let img = linear_image(affine, dims, a, b);
            // A random point within the hull of voxel centres.
            let ijk: [f64; 3] = std::array::from_fn(|d| u[d] * (dims[d] - 1) as f64);
            let x = img.world_of_voxel(ijk);
            let exact = a + b[0] * x[0] + b[1] * x[1] + b[2] * x[2];
            let got = img.sample(x).unwrap();
            prop_assert!((got - exact).abs() <= 1e-5 * (1.0 + exact.abs()), "{got} vs {exact}");
            // Beyond the half-voxel rim along any axis: None.
            for d in 0..3 {
                let mut out = ijk;
                out[d] = if u[d] < 0.5 { -0.51 } else { dims[d] as f64 - 0.49 };
                prop_assert_eq!(img.sample(img.world_of_voxel(out)), None);
            }
        }

        #[test]
        fn voxel_of_world_inverts_world_of_voxel(p in prop::array::uniform3(-50.0..50.0f64)) {
            let img = VoxelImage::with_affine([2, 2, 2], oblique_affine(), vec![0.0; 8]).unwrap();
            let q = img.voxel_of_world(img.world_of_voxel(p));
            for d in 0..3 {
                prop_assert!((q[d] - p[d]).abs() < 1e-9);
            }
        }
    }
}
