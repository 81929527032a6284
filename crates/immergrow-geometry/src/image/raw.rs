//! Headerless raw volumes and the sample decoding shared with the NIfTI reader.

use super::{io, ImageError, VoxelImage};
use std::path::Path;
use std::str::FromStr;

/// Storage type of one voxel sample in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RawType {
    /// Unsigned 8-bit integer.
    U8,
    /// Signed 8-bit integer.
    I8,
    /// Unsigned 16-bit integer.
    U16,
    /// Signed 16-bit integer.
    I16,
    /// Unsigned 32-bit integer.
    U32,
    /// Signed 32-bit integer.
    I32,
    /// IEEE 754 single precision.
    F32,
    /// IEEE 754 double precision (rounded to `f32` when read).
    F64,
}

impl RawType {
    /// Bytes per sample.
    pub(super) fn size(self) -> usize {
        match self {
            RawType::U8 | RawType::I8 => 1,
            RawType::U16 | RawType::I16 => 2,
            RawType::U32 | RawType::I32 | RawType::F32 => 4,
            RawType::F64 => 8,
        }
    }
}

/// Parses a sample type name, case-insensitively and ignoring surrounding whitespace:
/// `u8`/`uint8`, `i8`/`int8`, `u16`/`uint16`, `i16`/`int16`, `u32`/`uint32`,
/// `i32`/`int32`, `f32`/`float32`/`float`, `f64`/`float64`/`double`. Anything else is
/// [`ImageError::UnknownRawType`] naming the value.
impl FromStr for RawType {
    type Err = ImageError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = match s.trim().to_ascii_lowercase().as_str() {
            "u8" | "uint8" => RawType::U8,
            "i8" | "int8" => RawType::I8,
            "u16" | "uint16" => RawType::U16,
            "i16" | "int16" => RawType::I16,
            "u32" | "uint32" => RawType::U32,
            "i32" | "int32" => RawType::I32,
            "f32" | "float32" | "float" => RawType::F32,
            "f64" | "float64" | "double" => RawType::F64,
            _ => return Err(ImageError::UnknownRawType { value: s.to_string() }),
        };
        Ok(t)
    }
}

/// Byte order of multi-byte samples in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Endian {
    /// Least significant byte first (x86, most files).
    Little,
    /// Most significant byte first.
    Big,
}

/// Layout of a headerless raw volume: `header_bytes` bytes to skip, then exactly
/// `nx*ny*nz` samples of `data_type` in `endian` byte order, x fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct RawLayout {
    /// Number of voxels along i, j, k (each at least 1).
    pub dims: [usize; 3],
    /// Voxel edge lengths along i, j, k, world units (positive).
    pub spacing: [f64; 3],
    /// World position of the centre of voxel (0,0,0), world units.
    pub origin: [f64; 3],
    /// Sample storage type.
    pub data_type: RawType,
    /// Sample byte order.
    pub endian: Endian,
    /// Bytes at the start of the file (after decompression) to skip.
    pub header_bytes: usize,
}

/// Reads a raw volume with the given layout into an axis-aligned [`VoxelImage`].
///
/// The file may be gzip-compressed: if its size is not exactly the layout's and it starts
/// with the gzip magic `1f 8b`, it is decompressed first. The (decompressed) size must
/// equal `header_bytes + nx*ny*nz*sample_size` exactly: a shorter file is
/// [`ImageError::Truncated`], a longer one [`ImageError::SizeMismatch`], both stating the
/// expected and actual byte counts. Layout errors are [`ImageError::Invalid`].
pub fn read_raw(path: &Path, layout: &RawLayout) -> Result<VoxelImage, ImageError> {
    let with_path = |e: ImageError| match e {
        ImageError::Invalid { reason } => ImageError::Invalid {
            reason: format!("{}: raw layout: {reason}", path.display()),
        },
        other => other,
    };
    // Validate the layout before touching the file.
    super::voxel_count(layout.dims)
        .and_then(|_| super::axis_aligned_affine(layout.spacing, layout.origin))
        .map_err(with_path)?;
    let (expected, what) = expected_raw_size(path, layout)?;
    let mut bytes = io::read_file(path)?;
    let mut actual = bytes.len() as u64;
    if actual != expected && io::is_gzip(&bytes) {
        // Keep no more than the layout needs; the rest is only counted.
        let mut stream = io::Gunzip::new(path, &bytes);
        let mut kept = Vec::new();
        stream.fill(&mut kept, expected)?;
        actual = stream.finish()?;
        bytes = kept;
    }
    check_exact_size(path, &what, expected, actual)?;
    let data = decode_samples(&bytes[layout.header_bytes..], layout.data_type, layout.endian, None);
    VoxelImage::new(layout.dims, layout.spacing, layout.origin, data).map_err(with_path)
}

/// Expected total byte count and a description of it.
fn expected_raw_size(path: &Path, layout: &RawLayout) -> Result<(u64, String), ImageError> {
    let [nx, ny, nz] = layout.dims;
    let size = layout.data_type.size();
    let total = [nx, ny, nz, size]
        .iter()
        .try_fold(1u64, |acc, &n| acc.checked_mul(n as u64))
        .and_then(|d| d.checked_add(layout.header_bytes as u64))
        .ok_or_else(|| ImageError::Invalid {
            reason: format!("{}: raw layout: byte count overflows", path.display()),
        })?;
    let what = format!(
        "layout says {nx}x{ny}x{nz} voxels of {size} bytes after {} header bytes",
        layout.header_bytes
    );
    Ok((total, what))
}

fn check_exact_size(path: &Path, what: &str, expected: u64, actual: u64) -> Result<(), ImageError> {
    use std::cmp::Ordering::*;
    let (path, what) = (path.to_path_buf(), what.to_string());
    match actual.cmp(&expected) {
        Equal => Ok(()),
        Less => Err(ImageError::Truncated {
            path,
            what,
            expected,
            actual,
        }),
        Greater => Err(ImageError::SizeMismatch {
            path,
            what,
            expected,
            actual,
        }),
    }
}

/// Decodes consecutive samples (any trailing partial sample is ignored), applying
/// `value = slope * raw + inter` when `scale = Some((slope, inter))`.
pub(super) fn decode_samples(bytes: &[u8], ty: RawType, endian: Endian, scale: Option<(f64, f64)>) -> Vec<f32> {
    let big = endian == Endian::Big;
    macro_rules! decode {
        ($t:ty, $n:literal) => {
            convert::<$n>(bytes, scale, |b| {
                f64::from(if big {
                    <$t>::from_be_bytes(b)
                } else {
                    <$t>::from_le_bytes(b)
                })
            })
        };
    }
    match ty {
        RawType::U8 => decode!(u8, 1),
        RawType::I8 => decode!(i8, 1),
        RawType::U16 => decode!(u16, 2),
        RawType::I16 => decode!(i16, 2),
        RawType::U32 => decode!(u32, 4),
        RawType::I32 => decode!(i32, 4),
        RawType::F32 => decode!(f32, 4),
        RawType::F64 => decode!(f64, 8),
    }
}

fn convert<const N: usize>(bytes: &[u8], scale: Option<(f64, f64)>, read: impl Fn([u8; N]) -> f64) -> Vec<f32> {
    let samples = bytes.chunks_exact(N).map(|c| {
        let mut b = [0u8; N];
        b.copy_from_slice(c);
        read(b)
    });
    match scale {
        Some((slope, inter)) => samples.map(|v| (slope * v + inter) as f32).collect(),
        None => samples.map(|v| v as f32).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::test_util::{gzip, TempFile};

    fn layout(data_type: RawType, endian: Endian, header_bytes: usize) -> RawLayout {
        RawLayout {
            dims: [3, 2, 2],
            spacing: [0.5, 1.0, 2.0],
            origin: [1.0, 2.0, 3.0],
            data_type,
            endian,
            header_bytes,
        }
    }

    fn values() -> Vec<i16> {
        (0..12).map(|v| v * 1000 - 5000).collect()
    }

    fn encode(endian: Endian, header_bytes: usize) -> Vec<u8> {
        let mut bytes = vec![0xAB; header_bytes];
        for v in values() {
            let b = match endian {
                Endian::Little => v.to_le_bytes(),
                Endian::Big => v.to_be_bytes(),
            };
            bytes.extend_from_slice(&b);
        }
        bytes
    }

    #[test]
    fn read_raw_decodes_both_endiannesses_after_skipping_header_bytes() {
        for endian in [Endian::Little, Endian::Big] {
            for header_bytes in [0, 7] {
                let file = TempFile::new("volume.raw");
                file.write(&encode(endian, header_bytes));
                let img = read_raw(file.path(), &layout(RawType::I16, endian, header_bytes)).unwrap();
                let expected: Vec<f32> = values().into_iter().map(f32::from).collect();
                assert_eq!(img.data(), &expected[..]);
                assert_eq!(img.dims(), [3, 2, 2]);
                assert_eq!(img.world_of_voxel([2.0, 1.0, 1.0]), [2.0, 3.0, 5.0]);
            }
        }
    }

    #[test]
    fn read_raw_decompresses_gzip_detected_by_magic_bytes() {
        let file = TempFile::new("volume.raw");
        file.write(&gzip(&encode(Endian::Big, 5)));
        let img = read_raw(file.path(), &layout(RawType::I16, Endian::Big, 5)).unwrap();
        assert_eq!(img.value([2, 1, 1]), Some(6000.0));
    }

    #[test]
    fn read_raw_counts_the_whole_of_a_too_long_gzip_stream() {
        let file = TempFile::new("long.raw.gz");
        let mut bytes = encode(Endian::Big, 5);
        let exact = bytes.len() as u64;
        bytes.resize(bytes.len() + 100_000, 0);
        file.write(&gzip(&bytes));
        let err = read_raw(file.path(), &layout(RawType::I16, Endian::Big, 5)).unwrap_err();
        assert!(
            matches!(err, ImageError::SizeMismatch { expected, actual, .. } if expected == exact && actual == exact + 100_000),
            "{err:?}"
        );
    }

    #[test]
    fn read_raw_treats_exact_size_data_starting_with_gzip_magic_as_raw() {
        let file = TempFile::new("magic.raw");
        let mut bytes = vec![0x1f, 0x8b];
        bytes.resize(12, 7);
        file.write(&bytes);
        let img = read_raw(file.path(), &layout(RawType::U8, Endian::Little, 0)).unwrap();
        assert_eq!(&img.data()[..3], &[31.0, 139.0, 7.0]);
    }

    #[test]
    fn read_raw_rejects_short_and_long_files_stating_expected_and_actual_bytes() {
        let file = TempFile::new("size.raw");
        let good = encode(Endian::Little, 4);
        file.write(&good[..good.len() - 1]);
        let err = read_raw(file.path(), &layout(RawType::I16, Endian::Little, 4)).unwrap_err();
        assert!(
            matches!(
                err,
                ImageError::Truncated {
                    expected: 28,
                    actual: 27,
                    ..
                }
            ),
            "{err:?}"
        );
        let msg = err.to_string();
        assert!(
            msg.contains("size.raw") && msg.contains("28") && msg.contains("27"),
            "{msg}"
        );

        let mut long = good.clone();
        long.push(0);
        file.write(&long);
        let err = read_raw(file.path(), &layout(RawType::I16, Endian::Little, 4)).unwrap_err();
        assert!(
            matches!(
                err,
                ImageError::SizeMismatch {
                    expected: 28,
                    actual: 29,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains("29"), "{err}");
    }

    #[test]
    fn read_raw_rejects_invalid_layouts_naming_the_file() {
        let file = TempFile::new("layout.raw");
        file.write(&[0; 12]);
        let mut bad = layout(RawType::U8, Endian::Little, 0);
        bad.spacing[1] = 0.0;
        let err = read_raw(file.path(), &bad).unwrap_err();
        assert!(matches!(err, ImageError::Invalid { .. }), "{err:?}");
        assert!(err.to_string().contains("layout.raw"), "{err}");
        bad = layout(RawType::U8, Endian::Little, 0);
        bad.dims = [usize::MAX, 2, 2];
        assert!(matches!(read_raw(file.path(), &bad), Err(ImageError::Invalid { .. })));
    }

    #[test]
    fn decode_samples_handles_every_type_and_scaling() {
        let le = Endian::Little;
        assert_eq!(decode_samples(&[255, 1], RawType::U8, le, None), vec![255.0, 1.0]);
        assert_eq!(decode_samples(&[255, 1], RawType::I8, le, None), vec![-1.0, 1.0]);
        assert_eq!(decode_samples(&[0xff, 0xff], RawType::U16, le, None), vec![65535.0]);
        assert_eq!(
            decode_samples(&[0xff, 0xff], RawType::I16, Endian::Big, None),
            vec![-1.0]
        );
        assert_eq!(
            decode_samples(&7u32.to_be_bytes(), RawType::U32, Endian::Big, None),
            vec![7.0]
        );
        assert_eq!(
            decode_samples(&(-7i32).to_le_bytes(), RawType::I32, le, None),
            vec![-7.0]
        );
        assert_eq!(
            decode_samples(&1.5f32.to_be_bytes(), RawType::F32, Endian::Big, None),
            vec![1.5]
        );
        assert_eq!(
            decode_samples(&(-2.25f64).to_le_bytes(), RawType::F64, le, None),
            vec![-2.25]
        );
        assert_eq!(decode_samples(&[3], RawType::U8, le, Some((2.0, 1.0))), vec![7.0]);
    }

    #[test]
    fn raw_type_parses_short_and_long_names_and_rejects_others_by_name() {
        let cases = [
            ("u8", RawType::U8),
            ("uint8", RawType::U8),
            ("I8", RawType::I8),
            ("int8", RawType::I8),
            ("u16", RawType::U16),
            ("uint16", RawType::U16),
            ("i16", RawType::I16),
            ("int16", RawType::I16),
            ("u32", RawType::U32),
            ("uint32", RawType::U32),
            ("i32", RawType::I32),
            ("int32", RawType::I32),
            ("f32", RawType::F32),
            (" float32 ", RawType::F32),
            ("f64", RawType::F64),
            ("float64", RawType::F64),
            ("double", RawType::F64),
        ];
        for (s, t) in cases {
            assert_eq!(s.parse::<RawType>().unwrap(), t, "{s}");
        }
        let err = "complex64".parse::<RawType>().unwrap_err();
        assert!(matches!(&err, ImageError::UnknownRawType { value } if value == "complex64"));
        assert!(err.to_string().contains("complex64"));
    }
}
