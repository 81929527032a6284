use super::*;
use crate::image::test_util::{gzip, TempFile};
use approx::assert_relative_eq;
use proptest::prelude::*;

/// A NIfTI-1 header built field by field, independently of the writer under test.
#[derive(Clone)]
struct Spec {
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
    magic: [u8; 4],
}

impl Spec {
    fn int16(endian: Endian, dims: [i16; 3]) -> Self {
        Spec {
            endian,
            dim: [3, dims[0], dims[1], dims[2], 1, 1, 1, 1],
            datatype: 4,
            bitpix: 16,
            pixdim: [1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
            vox_offset: 352.0,
            scl_slope: 0.0,
            scl_inter: 0.0,
            qform_code: 0,
            sform_code: 0,
            quatern: [0.0; 3],
            qoffset: [0.0; 3],
            srow: [[0.0; 4]; 3],
            magic: *b"n+1\0",
        }
    }

    /// Header bytes, padded with zeros up to `vox_offset`.
    fn header(&self) -> Vec<u8> {
        let len = (self.vox_offset.max(348.0) as usize).max(348);
        let mut buf = vec![0u8; len];
        let big = self.endian == Endian::Big;
        let mut put = |off: usize, le: &[u8]| {
            let mut b = le.to_vec();
            if big {
                b.reverse();
            }
            buf[off..off + b.len()].copy_from_slice(&b);
        };
        put(0, &348i32.to_le_bytes());
        for (n, v) in self.dim.iter().enumerate() {
            put(40 + 2 * n, &v.to_le_bytes());
        }
        put(70, &self.datatype.to_le_bytes());
        put(72, &self.bitpix.to_le_bytes());
        for (n, v) in self.pixdim.iter().enumerate() {
            put(76 + 4 * n, &v.to_le_bytes());
        }
        put(108, &self.vox_offset.to_le_bytes());
        put(112, &self.scl_slope.to_le_bytes());
        put(116, &self.scl_inter.to_le_bytes());
        put(252, &self.qform_code.to_le_bytes());
        put(254, &self.sform_code.to_le_bytes());
        for n in 0..3 {
            put(256 + 4 * n, &self.quatern[n].to_le_bytes());
            put(268 + 4 * n, &self.qoffset[n].to_le_bytes());
            for c in 0..4 {
                put(280 + 16 * n + 4 * c, &self.srow[n][c].to_le_bytes());
            }
        }
        buf[344..348].copy_from_slice(&self.magic);
        buf
    }

    /// Header followed by int16 samples in the spec's byte order.
    fn file_i16(&self, values: &[i16]) -> Vec<u8> {
        let mut bytes = self.header();
        for v in values {
            let b = if self.endian == Endian::Big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            };
            bytes.extend_from_slice(&b);
        }
        bytes
    }
}

fn small_valid_file() -> Vec<u8> {
    Spec::int16(Endian::Little, [3, 2, 2]).file_i16(&[7; 12])
}

fn read_bytes(name: &str, bytes: &[u8]) -> Result<VoxelImage, ImageError> {
    let file = TempFile::new(name);
    file.write(bytes);
    read_nifti(file.path())
}

fn assert_affine_close(got: &[[f64; 4]; 3], want: &[[f64; 4]; 3], eps: f64) {
    for (g, w) in got.iter().flatten().zip(want.iter().flatten()) {
        assert!((g - w).abs() <= eps, "{got:?} vs {want:?}");
    }
}

fn test_image(affine: [[f64; 4]; 3]) -> VoxelImage {
    let dims = [4, 3, 5];
    let data = (0..60).map(|n| n as f32 * 0.25 - 3.0).collect();
    VoxelImage::with_affine(dims, affine, data).unwrap()
}

#[test]
fn write_then_read_round_trips_dims_affine_and_data_for_nii_and_nii_gz() {
    let axis_aligned = [[0.5, 0.0, 0.0, -10.5], [0.0, 1.25, 0.0, 20.25], [0.0, 0.0, 3.0, 3.0]];
    let permuted_flip = [[0.0, -2.0, 0.0, 5.0], [1.5, 0.0, 0.0, -3.0], [0.0, 0.0, -0.75, 8.0]];
    let shear = [[1.0, 0.5, 0.0, 1.0], [0.0, 1.0, 0.0, 2.0], [0.0, 0.0, 2.0, 3.0]];
    for affine in [axis_aligned, permuted_flip, shear] {
        for name in ["round-trip.nii", "round-trip.nii.gz"] {
            let image = test_image(affine);
            let file = TempFile::new(name);
            write_nifti(file.path(), &image).unwrap();
            let stored = std::fs::read(file.path()).unwrap();
            assert_eq!(io::is_gzip(&stored), name.ends_with(".gz"));
            let back = read_nifti(file.path()).unwrap();
            assert_eq!(back, image);
        }
    }
}

#[test]
fn round_trip_honours_anisotropic_spacing_and_origin_in_world_mapping_and_sampling() {
    let image = VoxelImage::from_fn([6, 5, 4], [0.5, 2.0, 1.5], [-20.0, 7.5, 100.0], |x| {
        (1.0 + 2.0 * x[0] - x[1] + 0.5 * x[2]) as f32
    })
    .unwrap();
    let file = TempFile::new("aniso.nii.gz");
    write_nifti(file.path(), &image).unwrap();
    let back = read_nifti(file.path()).unwrap();
    assert_eq!(back.spacing(), [0.5, 2.0, 1.5]);
    assert_eq!(back.world_of_voxel([0.0; 3]), [-20.0, 7.5, 100.0]);
    assert_eq!(back.world_of_voxel([2.0, 1.0, 3.0]), [-19.0, 9.5, 104.5]);
    let ijk = back.voxel_of_world([-19.0, 9.5, 104.5]);
    for (got, want) in ijk.into_iter().zip([2.0, 1.0, 3.0]) {
        assert_relative_eq!(got, want, epsilon = 1e-12);
    }
    let x = [-18.3, 12.1, 102.2];
    assert_relative_eq!(
        back.sample(x).unwrap(),
        1.0 + 2.0 * x[0] - x[1] + 0.5 * x[2],
        epsilon = 1e-4
    );
    assert_eq!(back.sample([-21.0, 10.0, 101.0]), None);
}

#[test]
fn written_qform_matches_an_oblique_affine_and_is_absent_for_shears() {
    let (s, c) = 25f64.to_radians().sin_cos();
    let oblique = [
        [0.8 * c, -1.1 * s, 0.0, 3.0],
        [0.8 * s, 1.1 * c, 0.0, -4.0],
        [0.0, 0.0, -2.0, 5.5],
    ];
    let file = TempFile::new("qform.nii");
    write_nifti(file.path(), &test_image(oblique)).unwrap();
    let mut bytes = std::fs::read(file.path()).unwrap();
    assert_eq!(i16::from_le_bytes([bytes[252], bytes[253]]), 1);
    bytes[254..256].copy_from_slice(&0i16.to_le_bytes()); // drop the sform
    let from_qform = read_bytes("qform-only.nii", &bytes).unwrap();
    assert_affine_close(from_qform.affine(), &oblique, 1e-5);
    let shear = [[1.0, 0.5, 0.0, 1.0], [0.0, 1.0, 0.0, 2.0], [0.0, 0.0, 2.0, 3.0]];
    write_nifti(file.path(), &test_image(shear)).unwrap();
    let bytes = std::fs::read(file.path()).unwrap();
    assert_eq!(i16::from_le_bytes([bytes[252], bytes[253]]), 0);
}

#[test]
fn quaternion_conversions_invert_each_other_for_all_branches() {
    let rotations = [
        Matrix3::identity(),
        Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
        Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0),
        Matrix3::new(-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0),
        *nalgebra::Rotation3::from_euler_angles(0.3, -1.2, 2.9).matrix(),
        *nalgebra::Rotation3::from_euler_angles(3.0, 0.1, -0.4).matrix(),
    ];
    for r in rotations {
        let back = rotation_of_quaternion(quaternion_of_rotation(&r));
        assert!((back - r).amax() < 1e-12, "{r} -> {back}");
    }
}

#[test]
fn hand_built_big_endian_int16_with_scaling_and_qform_only_reads_correctly() {
    let mut spec = Spec::int16(Endian::Big, [3, 2, 2]);
    spec.pixdim[..4].copy_from_slice(&[-1.0, 2.0, 3.0, 4.0]); // qfac = -1
    spec.scl_slope = 2.0;
    spec.scl_inter = 1.0;
    spec.qform_code = 1;
    let h = std::f32::consts::FRAC_1_SQRT_2; // 90 degrees about z: a = d = 1/sqrt(2)
    spec.quatern = [0.0, 0.0, h];
    spec.qoffset = [10.0, 20.0, 30.0];
    spec.srow = [[9.0; 4]; 3]; // ignored: sform_code = 0
    let stored: Vec<i16> = (0..12).map(|n| n * 100 - 600).collect();
    let image = read_bytes("hand-built.nii", &spec.file_i16(&stored)).unwrap();
    assert_eq!(image.dims(), [3, 2, 2]);
    let expected: Vec<f32> = stored.iter().map(|&v| 2.0 * f32::from(v) + 1.0).collect();
    assert_eq!(image.data(), &expected[..]);
    let want = [[0.0, -3.0, 0.0, 10.0], [2.0, 0.0, 0.0, 20.0], [0.0, 0.0, -4.0, 30.0]];
    assert_affine_close(image.affine(), &want, 1e-6);
    let x = image.world_of_voxel([1.0, 1.0, 1.0]);
    assert_relative_eq!(x[0], 7.0, epsilon = 1e-6);
    assert_relative_eq!(x[1], 22.0, epsilon = 1e-6);
    assert_relative_eq!(x[2], 26.0, epsilon = 1e-6);
}

#[test]
fn without_sform_or_qform_the_affine_is_diag_pixdim_and_4d_with_one_volume_is_accepted() {
    let mut spec = Spec::int16(Endian::Little, [2, 2, 1]);
    spec.dim[0] = 4;
    spec.pixdim[1..4].copy_from_slice(&[0.5, 0.25, 2.0]);
    spec.vox_offset = 400.0; // with extension bytes before the data
    let image = read_bytes("pixdim.nii", &spec.file_i16(&[1, -2, 3, -4])).unwrap();
    assert_eq!(image.data(), &[1.0, -2.0, 3.0, -4.0]);
    let want = [[0.5, 0.0, 0.0, 0.0], [0.0, 0.25, 0.0, 0.0], [0.0, 0.0, 2.0, 0.0]];
    assert_eq!(image.affine(), &want);
}

#[test]
fn cut_data_is_truncated_naming_expected_and_actual_sizes() {
    let spec = Spec::int16(Endian::Little, [64, 64, 64]);
    let mut bytes = spec.header();
    bytes.resize(1000, 0);
    let file = TempFile::new("cut.nii");
    file.write(&bytes);
    let err = read_nifti(file.path()).unwrap_err();
    assert!(
        matches!(
            err,
            ImageError::Truncated {
                expected: 524_640,
                actual: 1000,
                ..
            }
        ),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(msg.contains("cut.nii"), "{msg}");
    assert!(
        msg.contains("64x64x64 voxels of 2 bytes at offset 352 (524640 bytes), file has 1000 bytes"),
        "{msg}"
    );
}

#[test]
fn file_shorter_than_the_header_is_truncated() {
    let err = read_bytes("short.nii", &small_valid_file()[..200]).unwrap_err();
    assert!(
        matches!(
            err,
            ImageError::Truncated {
                expected: 348,
                actual: 200,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(read_bytes("empty.nii", &[]).is_err());
}

#[test]
fn wrong_sizeof_hdr_or_magic_is_a_bad_header() {
    let mut bytes = small_valid_file();
    bytes[0] = 0;
    let err = read_bytes("sizeof.nii", &bytes).unwrap_err();
    assert!(matches!(err, ImageError::BadHeader { .. }), "{err:?}");
    assert!(err.to_string().contains("sizeof_hdr"), "{err}");

    for magic in [*b"nope", *b"ni1\0"] {
        let mut spec = Spec::int16(Endian::Little, [3, 2, 2]);
        spec.magic = magic;
        let err = read_bytes("magic.nii", &spec.file_i16(&[0; 12])).unwrap_err();
        assert!(matches!(err, ImageError::BadHeader { .. }), "{err:?}");
        let msg = err.to_string();
        assert!(msg.contains("magic") && msg.contains("magic.nii"), "{msg}");
    }
}

#[test]
fn unsupported_datatype_names_the_code() {
    let mut spec = Spec::int16(Endian::Big, [3, 2, 2]);
    spec.datatype = 32; // complex64
    spec.bitpix = 64;
    let err = read_bytes("complex.nii", &spec.file_i16(&[0; 48])).unwrap_err();
    assert!(
        matches!(err, ImageError::UnsupportedDataType { code: 32, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("complex64"), "{err}");
}

#[test]
fn invalid_header_fields_are_bad_headers() {
    let base = Spec::int16(Endian::Little, [3, 2, 2]);
    let mut cases = Vec::new();
    let mut s = base.clone();
    s.dim[0] = 5;
    cases.push((s, "dim[0] is 5"));
    let mut s = base.clone();
    s.dim[0] = 4;
    s.dim[4] = 2;
    cases.push((s, "dim[0] is 4"));
    let mut s = base.clone();
    s.dim[2] = 0;
    cases.push((s, "non-positive size"));
    let mut s = base.clone();
    s.pixdim[2] = 0.0;
    cases.push((s, "non-positive spacing"));
    let mut s = base.clone();
    s.pixdim[3] = -1.0;
    s.qform_code = 1;
    cases.push((s, "non-positive spacing"));
    let mut s = base.clone();
    s.bitpix = 8;
    cases.push((s, "bitpix"));
    let mut s = base.clone();
    s.vox_offset = 350.5;
    cases.push((s, "vox_offset"));
    let mut s = base.clone();
    s.scl_slope = 1.0;
    s.scl_inter = f32::NAN;
    cases.push((s, "scl_inter"));
    let mut s = base.clone();
    s.sform_code = 2; // all-zero srow: singular
    cases.push((s, "sform"));
    for (spec, needle) in cases {
        let err = read_bytes("fields.nii", &spec.file_i16(&[0; 12])).unwrap_err();
        assert!(matches!(err, ImageError::BadHeader { .. }), "{needle}: {err:?}");
        assert!(err.to_string().contains(needle), "{needle}: {err}");
    }
}

#[test]
fn corrupt_or_cut_gzip_is_an_error_not_a_panic() {
    let packed = gzip(&small_valid_file());
    let err = read_bytes("cut.nii.gz", &packed[..packed.len() / 2]).unwrap_err();
    assert!(matches!(err, ImageError::Decompress { .. }), "{err:?}");
    assert!(err.to_string().contains("cut.nii.gz"), "{err}");
    for at in [10, packed.len() / 2, packed.len() - 6] {
        let mut bad = packed.clone();
        bad[at] ^= 0x5a;
        assert!(read_bytes("corrupt.nii.gz", &bad).is_err());
    }
}

#[test]
fn gzipped_data_beyond_the_header_size_are_ignored_but_checked() {
    let valid = small_valid_file();
    let mut long = valid.clone();
    long.resize(valid.len() + 1_000_000, 7);
    let packed = gzip(&long);
    let image = read_bytes("long.nii.gz", &packed).unwrap();
    assert_eq!(image, read_bytes("short.nii", &valid).unwrap());
    // Damage to the trailing, unused data is still a corrupt stream.
    let mut bad = packed.clone();
    let at = bad.len() - 6;
    bad[at] ^= 0x5a;
    let err = read_bytes("long.nii.gz", &bad).unwrap_err();
    assert!(matches!(err, ImageError::Decompress { .. }), "{err:?}");
}

#[test]
fn oversized_dimensions_are_rejected_by_the_writer() {
    let image = VoxelImage::new([40_000, 1, 1], [1.0; 3], [0.0; 3], vec![0.0; 40_000]).unwrap();
    let file = TempFile::new("huge.nii");
    let err = write_nifti(file.path(), &image).unwrap_err();
    assert!(matches!(err, ImageError::Invalid { .. }), "{err:?}");
    assert!(!file.path().exists());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..1200), gz in any::<bool>()) {
        let bytes = if gz { gzip(&bytes) } else { bytes };
        let _ = read_bytes("random.nii", &bytes);
    }

    #[test]
    fn mutated_valid_files_never_panic(
        edits in prop::collection::vec((0usize..400, any::<u8>()), 1..12),
        cut in 0usize..400,
        gz in any::<bool>(),
    ) {
        let mut bytes = small_valid_file();
        for (at, v) in edits {
            if at < bytes.len() {
                bytes[at] = v;
            }
        }
        bytes.truncate(bytes.len().min(cut.max(300)));
        let bytes = if gz { gzip(&bytes) } else { bytes };
        let _ = read_bytes("mutated.nii", &bytes);
    }

    #[test]
    fn mutated_geometry_fields_never_panic(
        pixdim in prop::array::uniform4(any::<f32>()),
        quatern in prop::array::uniform3(any::<f32>()),
        offset in any::<f32>(),
        codes in (any::<i16>(), any::<i16>()),
        dim in prop::array::uniform4(any::<i16>()),
    ) {
        let mut spec = Spec::int16(Endian::Big, [3, 2, 2]);
        spec.pixdim[..4].copy_from_slice(&pixdim);
        spec.quatern = quatern;
        spec.qoffset = [offset; 3];
        spec.srow[0][0] = offset;
        (spec.qform_code, spec.sform_code) = codes;
        spec.dim[..4].copy_from_slice(&dim);
        let _ = read_bytes("geometry.nii", &spec.file_i16(&[1; 12]));
    }
}
