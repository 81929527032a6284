//! NIfTI-1 single-file (`.nii`, `.nii.gz`) reading and writing, written from the
//! NIfTI-1 specification (348-byte header, magic `n+1\0`).

use super::raw::decode_samples;
use super::{io, Endian, ImageError, RawType, VoxelImage};
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

/// Size of the NIfTI-1 header (`sizeof_hdr`).
const HEADER_SIZE: usize = 348;
/// Offset of the voxel data in files we write: header plus the 4-byte extension flag.
const WRITE_OFFSET: usize = 352;
/// NIfTI datatype code for float32.
const DT_FLOAT32: i16 = 16;

/// Human-readable name of a NIfTI datatype code (for error messages).
pub(super) fn datatype_name(code: i16) -> &'static str {
    match code {
        0 => "unknown",
        1 => "binary",
        2 => "uint8",
        4 => "int16",
        8 => "int32",
        16 => "float32",
        32 => "complex64",
        64 => "float64",
        128 => "rgb24",
        256 => "int8",
        512 => "uint16",
        768 => "uint32",
        1024 => "int64",
        1280 => "uint64",
        1536 => "float128",
        1792 => "complex128",
        2048 => "complex256",
        2304 => "rgba32",
        _ => "not a NIfTI-1 code",
    }
}

fn raw_type_of(code: i16) -> Option<RawType> {
    Some(match code {
        2 => RawType::U8,
        256 => RawType::I8,
        4 => RawType::I16,
        512 => RawType::U16,
        8 => RawType::I32,
        768 => RawType::U32,
        16 => RawType::F32,
        64 => RawType::F64,
        _ => return None,
    })
}

/// The header fields this reader uses, already byte-swapped.
struct Header {
    endian: Endian,
    dim: [i16; 8],
    datatype: i16,
    bitpix: i16,
    pixdim: [f32; 8],
    vox_offset: f32,
    scl_slope: f32,
    scl_inter: f32,
    qform_code: i16,
    sform_code: i16,
    quatern: [f32; 3],
    qoffset: [f32; 3],
    srow: [[f32; 4]; 3],
}

/// Fixed-size fields of a byte buffer in a given byte order.
struct Fields<'a> {
    bytes: &'a [u8],
    endian: Endian,
}

impl Fields<'_> {
    fn take<const N: usize>(&self, off: usize) -> [u8; N] {
        let mut b = [0u8; N];
        b.copy_from_slice(&self.bytes[off..off + N]);
        if self.endian == Endian::Big {
            b.reverse();
        }
        b
    }
    fn i16(&self, off: usize) -> i16 {
        i16::from_le_bytes(self.take(off))
    }
    fn f32(&self, off: usize) -> f32 {
        f32::from_le_bytes(self.take(off))
    }
    fn f32s<const N: usize>(&self, off: usize) -> [f32; N] {
        std::array::from_fn(|n| self.f32(off + 4 * n))
    }
}

fn bad_header(path: &Path, reason: impl Into<String>) -> ImageError {
    ImageError::BadHeader {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Detects the byte order from `sizeof_hdr` (348 in either order), checks the size and
/// the magic, and extracts the fields.
fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header, ImageError> {
    if bytes.len() >= 4 {
        let first: [u8; 4] = [bytes[0], bytes[1], bytes[2], bytes[3]];
        if i32::from_le_bytes(first) != HEADER_SIZE as i32 && i32::from_be_bytes(first) != HEADER_SIZE as i32 {
            return Err(bad_header(
                path,
                format!(
                    "sizeof_hdr is {} (little-endian) / {} (big-endian), not 348: not a NIfTI-1 file",
                    i32::from_le_bytes(first),
                    i32::from_be_bytes(first)
                ),
            ));
        }
    }
    if bytes.len() < HEADER_SIZE {
        return Err(ImageError::Truncated {
            path: path.to_path_buf(),
            what: "a NIfTI-1 header".to_string(),
            expected: HEADER_SIZE as u64,
            actual: bytes.len() as u64,
        });
    }
    check_magic(path, &bytes[344..348])?;
    let endian = if i32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) == 348 {
        Endian::Little
    } else {
        Endian::Big
    };
    let f = Fields { bytes, endian };
    Ok(Header {
        endian,
        dim: std::array::from_fn(|n| f.i16(40 + 2 * n)),
        datatype: f.i16(70),
        bitpix: f.i16(72),
        pixdim: f.f32s(76),
        vox_offset: f.f32(108),
        scl_slope: f.f32(112),
        scl_inter: f.f32(116),
        qform_code: f.i16(252),
        sform_code: f.i16(254),
        quatern: f.f32s(256),
        qoffset: f.f32s(268),
        srow: [f.f32s(280), f.f32s(296), f.f32s(312)],
    })
}

fn check_magic(path: &Path, magic: &[u8]) -> Result<(), ImageError> {
    match magic {
        b"n+1\0" => Ok(()),
        b"ni1\0" => Err(bad_header(
            path,
            "magic \"ni1\" marks a .hdr/.img pair, which is not supported (only single-file .nii)",
        )),
        _ => Err(bad_header(
            path,
            format!(
                "bad magic \"{}\" at offset 344, expected \"n+1\\0\"",
                magic.escape_ascii()
            ),
        )),
    }
}

impl Header {
    /// `dim[1..=3]`, requiring `dim[0] == 3`, or `dim[0] == 4` with `dim[4] == 1`.
    fn dims(&self, path: &Path) -> Result<[usize; 3], ImageError> {
        let d = self.dim;
        let rank_ok = d[0] == 3 || (d[0] == 4 && d[4] == 1);
        if !rank_ok {
            return Err(bad_header(
                path,
                format!(
                    "dim[0] is {} (dim = {d:?}): only 3D images (dim[0] = 3, or 4 with dim[4] = 1) are supported",
                    d[0]
                ),
            ));
        }
        if d[1..4].iter().any(|&n| n < 1) {
            return Err(bad_header(path, format!("non-positive size in dim = {d:?}")));
        }
        Ok([d[1] as usize, d[2] as usize, d[3] as usize])
    }

    /// The sample type, with `bitpix` checked against it.
    fn raw_type(&self, path: &Path) -> Result<RawType, ImageError> {
        let ty = raw_type_of(self.datatype).ok_or_else(|| ImageError::UnsupportedDataType {
            path: path.to_path_buf(),
            code: self.datatype,
        })?;
        let bits = 8 * ty.size() as i16;
        if self.bitpix != bits {
            return Err(bad_header(
                path,
                format!(
                    "bitpix {} does not match datatype {} ({bits} bits)",
                    self.bitpix,
                    datatype_name(self.datatype)
                ),
            ));
        }
        Ok(ty)
    }

    /// `vox_offset` as a byte offset: finite, integral, at least 348.
    fn data_offset(&self, path: &Path) -> Result<u64, ImageError> {
        let v = self.vox_offset;
        if !(v.is_finite() && v >= HEADER_SIZE as f32 && v.fract() == 0.0 && v <= u32::MAX as f32) {
            return Err(bad_header(
                path,
                format!("vox_offset {v} is not a whole byte offset of at least 348"),
            ));
        }
        Ok(v as u64)
    }

    /// The bytes the file needs: `vox_offset` plus the voxel data of `dim` and `datatype`,
    /// all checked.
    fn file_size(&self, path: &Path) -> Result<u64, ImageError> {
        let dims = self.dims(path)?;
        let ty = self.raw_type(path)?;
        let offset = self.data_offset(path)?;
        // At most 32767³ voxels of 8 bytes after a u32 offset: far below u64::MAX.
        let voxels: u64 = dims.iter().map(|&n| n as u64).product();
        Ok(offset + voxels * ty.size() as u64)
    }

    /// `Some((slope, inter))` when `scl_slope` is non-zero and finite.
    fn scaling(&self, path: &Path) -> Result<Option<(f64, f64)>, ImageError> {
        let (slope, inter) = (f64::from(self.scl_slope), f64::from(self.scl_inter));
        if slope == 0.0 || !slope.is_finite() {
            return Ok(None);
        }
        if !inter.is_finite() {
            return Err(bad_header(
                path,
                format!("scl_inter is {inter} while scl_slope is {slope}"),
            ));
        }
        Ok(Some((slope, inter)))
    }

    /// The voxel-to-world affine: sform if `sform_code > 0`, else the qform if
    /// `qform_code > 0`, else `diag(pixdim[1..=3])` with zero offset. Also returns the
    /// name of the source used (for error messages).
    fn affine(&self, path: &Path) -> Result<([[f64; 4]; 3], &'static str), ImageError> {
        if self.sform_code > 0 {
            let a = std::array::from_fn(|r| std::array::from_fn(|c| f64::from(self.srow[r][c])));
            return Ok((a, "sform"));
        }
        let spacing = self.spacing(path)?;
        if self.qform_code > 0 {
            return Ok((self.qform_affine(path, spacing)?, "qform"));
        }
        let a = std::array::from_fn(|r| {
            let mut row = [0.0; 4];
            row[r] = spacing[r];
            row
        });
        Ok((a, "pixdim"))
    }

    fn spacing(&self, path: &Path) -> Result<[f64; 3], ImageError> {
        let s = [1, 2, 3].map(|n| f64::from(self.pixdim[n]));
        if s.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(bad_header(path, format!("non-positive spacing pixdim[1..=3] = {s:?}")));
        }
        Ok(s)
    }

    /// NIfTI method 2: `x = R * [i*dx, j*dy, qfac*k*dz] + qoffset`, `R` from the unit
    /// quaternion `(a, b, c, d)` with `a = sqrt(1 - b^2 - c^2 - d^2)`, qfac = pixdim[0]
    /// (-1 if negative, else 1).
    fn qform_affine(&self, path: &Path, spacing: [f64; 3]) -> Result<[[f64; 4]; 3], ImageError> {
        let q = self.quatern.map(f64::from);
        let t = self.qoffset.map(f64::from);
        if q.iter().chain(&t).any(|v| !v.is_finite()) {
            return Err(bad_header(path, format!("non-finite quaternion {q:?} or offset {t:?}")));
        }
        let r = rotation_of_quaternion(q);
        let qfac = if self.pixdim[0] < 0.0 { -1.0 } else { 1.0 };
        let scale = [spacing[0], spacing[1], qfac * spacing[2]];
        Ok(std::array::from_fn(|row| {
            [
                r[(row, 0)] * scale[0],
                r[(row, 1)] * scale[1],
                r[(row, 2)] * scale[2],
                t[row],
            ]
        }))
    }
}

/// Rotation matrix of the quaternion with vector part `(b, c, d)` and scalar part
/// `a = sqrt(1 - b^2 - c^2 - d^2)`; if that is (nearly) imaginary, `a = 0` and `(b, c, d)`
/// is normalised.
fn rotation_of_quaternion([b, c, d]: [f64; 3]) -> Matrix3<f64> {
    let a2 = 1.0 - (b * b + c * c + d * d);
    let (a, b, c, d) = if a2 < 1e-7 {
        let n = (b * b + c * c + d * d).sqrt();
        (0.0, b / n, c / n, d / n)
    } else {
        (a2.sqrt(), b, c, d)
    };
    Matrix3::new(
        a * a + b * b - c * c - d * d,
        2.0 * (b * c - a * d),
        2.0 * (b * d + a * c),
        2.0 * (b * c + a * d),
        a * a + c * c - b * b - d * d,
        2.0 * (c * d - a * b),
        2.0 * (b * d - a * c),
        2.0 * (c * d + a * b),
        a * a + d * d - b * b - c * c,
    )
}

/// Vector part `(b, c, d)` of the unit quaternion with non-negative scalar part that
/// represents the proper rotation `r`.
fn quaternion_of_rotation(r: &Matrix3<f64>) -> [f64; 3] {
    let trace = r.trace();
    let (a, b, c, d) = if trace > 0.0 {
        let s = 2.0 * (trace + 1.0).sqrt();
        (
            0.25 * s,
            (r[(2, 1)] - r[(1, 2)]) / s,
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(1, 0)] - r[(0, 1)]) / s,
        )
    } else if r[(0, 0)] > r[(1, 1)] && r[(0, 0)] > r[(2, 2)] {
        let s = 2.0 * (1.0 + r[(0, 0)] - r[(1, 1)] - r[(2, 2)]).sqrt();
        (
            (r[(2, 1)] - r[(1, 2)]) / s,
            0.25 * s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
        )
    } else if r[(1, 1)] > r[(2, 2)] {
        let s = 2.0 * (1.0 + r[(1, 1)] - r[(0, 0)] - r[(2, 2)]).sqrt();
        (
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            0.25 * s,
            (r[(1, 2)] + r[(2, 1)]) / s,
        )
    } else {
        let s = 2.0 * (1.0 + r[(2, 2)] - r[(0, 0)] - r[(1, 1)]).sqrt();
        (
            (r[(1, 0)] - r[(0, 1)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
            (r[(1, 2)] + r[(2, 1)]) / s,
            0.25 * s,
        )
    };
    let sign = if a < 0.0 { -1.0 } else { 1.0 };
    let n = sign * (a * a + b * b + c * c + d * d).sqrt();
    [b / n, c / n, d / n]
}

/// Quaternion `(b, c, d)` and qfac of the affine's 3x3 part when it is a rotation times a
/// positive diagonal scaling (orthogonal columns, to 1e-6 relative); `None` otherwise.
fn qform_of(affine: &[[f64; 4]; 3], spacing: [f64; 3]) -> Option<([f64; 3], f64)> {
    let m = Matrix3::from_fn(|r, c| affine[r][c]);
    let mut rot = m * Matrix3::from_diagonal(&Vector3::from(spacing.map(|s| 1.0 / s)));
    let defect = (rot.transpose() * rot - Matrix3::identity()).amax();
    if defect.is_nan() || defect > 1e-6 {
        return None;
    }
    let qfac = if rot.determinant() < 0.0 {
        rot.column_mut(2).neg_mut();
        -1.0
    } else {
        1.0
    };
    Some((quaternion_of_rotation(&rot), qfac))
}

/// Reads a single-file NIfTI-1 image (`.nii`, or gzip-compressed `.nii.gz`; compression is
/// detected from the magic bytes `1f 8b`, not the file name).
///
/// * Byte order: detected from `sizeof_hdr` (348 read little- or big-endian).
/// * Sizes: `dim[0]` must be 3, or 4 with `dim[4] == 1`; `dim[1..=3]` are the voxel counts.
/// * Types: uint8, int8, int16, uint16, int32, uint32, float32, float64 (`bitpix` must
///   match); values become `f32` (float64 is rounded).
/// * Scaling: `value = scl_slope * stored + scl_inter` when `scl_slope` is non-zero and
///   finite.
/// * Geometry: the sform if `sform_code > 0`, else the qform (quaternion, qfac =
///   `pixdim[0]`, spacing `pixdim[1..=3]`) if `qform_code > 0`, else `diag(pixdim[1..=3])`.
///   World coordinates are the file's (RAS+, usually mm; `xyzt_units` is not applied).
/// * Extensions are skipped; bytes after the voxel data are ignored.
///
/// Malformed files give an [`ImageError`] naming the path and the problem.
pub fn read_nifti(path: &Path) -> Result<VoxelImage, ImageError> {
    let stored = io::read_file(path)?;
    let bytes = if io::is_gzip(&stored) {
        gunzip_image(path, &stored)?
    } else {
        stored
    };
    let header = parse_header(path, &bytes)?;
    let expected = header.file_size(path)?;
    let dims = header.dims(path)?;
    let ty = header.raw_type(path)?;
    let offset = header.data_offset(path)?;
    if (bytes.len() as u64) < expected {
        return Err(ImageError::Truncated {
            path: path.to_path_buf(),
            what: format!(
                "header says {}x{}x{} voxels of {} bytes at offset {offset}",
                dims[0],
                dims[1],
                dims[2],
                ty.size()
            ),
            expected,
            actual: bytes.len() as u64,
        });
    }
    let scaling = header.scaling(path)?;
    let (affine, source) = header.affine(path)?;
    let data = decode_samples(&bytes[offset as usize..expected as usize], ty, header.endian, scaling);
    VoxelImage::with_affine(dims, affine, data).map_err(|e| match e {
        ImageError::Invalid { reason } => bad_header(path, format!("{source}: {reason}")),
        other => other,
    })
}

/// The decompressed header and voxel data of a gzipped file: the header first, then as many
/// bytes as it says the file holds (and no more: trailing data are decompressed to check
/// the stream, but not kept). A header that does not parse is returned alone, for
/// [`read_nifti`] to report.
fn gunzip_image(path: &Path, compressed: &[u8]) -> Result<Vec<u8>, ImageError> {
    let mut stream = io::Gunzip::new(path, compressed);
    let mut bytes = Vec::new();
    stream.fill(&mut bytes, HEADER_SIZE as u64)?;
    let Ok(size) = parse_header(path, &bytes).and_then(|h| h.file_size(path)) else {
        return Ok(bytes);
    };
    stream.fill(&mut bytes, size)?;
    stream.finish()?;
    Ok(bytes)
}

/// Little-endian header field writer.
struct Out(Vec<u8>);

impl Out {
    fn put(&mut self, off: usize, b: &[u8]) {
        self.0[off..off + b.len()].copy_from_slice(b);
    }
    fn i16(&mut self, off: usize, v: i16) {
        self.put(off, &v.to_le_bytes());
    }
    fn f32(&mut self, off: usize, v: f64) {
        self.put(off, &(v as f32).to_le_bytes());
    }
}

/// The complete file contents (header, empty extension flag, float32 data).
fn encode(path: &Path, image: &VoxelImage) -> Result<Vec<u8>, ImageError> {
    let dims = image.dims();
    if let Some(n) = dims.iter().find(|&&n| n > i16::MAX as usize) {
        return Err(ImageError::Invalid {
            reason: format!("{}: dimension {n} exceeds the NIfTI-1 limit 32767", path.display()),
        });
    }
    let affine = image.affine();
    if affine.iter().flatten().any(|v| v.abs() > f64::from(f32::MAX)) {
        return Err(ImageError::Invalid {
            reason: format!("{}: affine {affine:?} does not fit in float32", path.display()),
        });
    }
    let spacing = image.spacing();
    let mut out = Out(vec![0u8; WRITE_OFFSET + 4 * image.data().len()]);
    out.put(0, &(HEADER_SIZE as i32).to_le_bytes());
    out.put(38, b"r");
    for (n, v) in [3, dims[0], dims[1], dims[2], 1, 1, 1, 1].into_iter().enumerate() {
        out.i16(40 + 2 * n, v as i16);
    }
    out.i16(70, DT_FLOAT32);
    out.i16(72, 32);
    for (n, s) in spacing.into_iter().enumerate() {
        out.f32(80 + 4 * n, s);
    }
    out.f32(108, WRITE_OFFSET as f64);
    out.f32(112, 1.0);
    out.put(123, &[2]); // xyzt_units: NIFTI_UNITS_MM
    out.put(148, b"immergrow");
    out.i16(254, 1); // sform_code: NIFTI_XFORM_SCANNER_ANAT
    for (r, row) in affine.iter().enumerate() {
        for (c, &v) in row.iter().enumerate() {
            out.f32(280 + 16 * r + 4 * c, v);
        }
    }
    let qfac = match qform_of(affine, spacing) {
        Some((quat, qfac)) => {
            out.i16(252, 1);
            for n in 0..3 {
                out.f32(256 + 4 * n, quat[n]);
                out.f32(268 + 4 * n, affine[n][3]);
            }
            qfac
        }
        None => 1.0,
    };
    out.f32(76, qfac);
    out.put(344, b"n+1\0");
    for (n, v) in image.data().iter().enumerate() {
        out.put(WRITE_OFFSET + 4 * n, &v.to_le_bytes());
    }
    Ok(out.0)
}

/// Writes `image` as a single-file NIfTI-1 image: little-endian float32 data at offset
/// 352, `sform_code = 1` with the affine as `srow_x/y/z`, and a matching qform
/// (`qform_code = 1`, `pixdim[0]` = qfac) when the affine's 3x3 part is a rotation times a
/// positive scaling, else `qform_code = 0`. `pixdim[1..=3]` is [`VoxelImage::spacing`];
/// units are declared as millimetres. The file is gzip-compressed when `path` ends in
/// `.gz`, and written atomically (temporary file in the same directory, then renamed).
///
/// Errors: a dimension above 32767 or an affine entry beyond float32 range
/// ([`ImageError::Invalid`]); I/O failures ([`ImageError::Io`]).
pub fn write_nifti(path: &Path, image: &VoxelImage) -> Result<(), ImageError> {
    let bytes = encode(path, image)?;
    let gzip = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gz"));
    io::write_atomic(path, &bytes, gzip)
}

#[cfg(test)]
mod tests;
