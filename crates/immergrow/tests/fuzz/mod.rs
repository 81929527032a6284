//! A fuzz driver for the scene reader and the voxel-image readers, shared by the test
//! `fuzz_inputs` (a short, fixed-seed form) and the example `fuzz_inputs` (a long form,
//! bounded in time, that prints a table).
//!
//! Inputs are made by a small deterministic xorshift generator:
//!
//! - **scene mutations**: the shipped scenes and a few built-in ones, mutated by byte flips,
//!   deletions and insertions, line deletions, duplications, swaps and splices from other
//!   scenes, numbers replaced by extremes (0, −1, 1e308, nan, inf, 2³², 1e12, ...), strings
//!   replaced by names of other variants, key = value lines of the grammar inserted, deep
//!   nesting of arrays, tables, expressions and CSG parts, truncation;
//! - **scene grammar**: scenes written from scratch from a grammar of every section's keys,
//!   with plausible and implausible values;
//! - **image scenes**: scenes whose body is a (possibly damaged) image file;
//! - **nifti**, **nifti.gz**, **raw**: image files cut at every header field, with flipped
//!   bits, absurd dims, pixdim, vox_offset, datatype, bitpix, scalings and affines, corrupt
//!   or inflating gzip streams, and raw layouts of absurd sizes.
//!
//! Every input must give `Ok` or an error that names its place: a scene error has a key (or,
//! for TOML syntax, a line), and a line whenever its key or a table holding it is written in
//! the file; an image error names the file and, for a bad header, the field. A valid scene
//! must also survive writing and reading back unchanged. Panics are caught per input and
//! counted as crashes; a stack overflow or an allocation failure would end the process.

#![allow(dead_code)]

use immergrow::geometry::image::{
    read_nifti, read_raw, write_nifti, Endian, ImageError, RawLayout, RawType, VoxelImage,
};
use immergrow::scene::{Purpose, Scene, SceneError, SceneErrorKind};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, Once};
use std::time::{Duration, Instant};

// ---------------------------------------------------------------------------------------
// Allocation tracking
// ---------------------------------------------------------------------------------------

static LARGEST: AtomicUsize = AtomicUsize::new(0);
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grow(size: usize) {
    let live = LIVE.fetch_add(size, Ordering::Relaxed) + size;
    PEAK.fetch_max(live, Ordering::Relaxed);
}

/// The system allocator, recording the largest single request since [`take_largest`]. A
/// binary installs it with `#[global_allocator] static A: Tracking = Tracking;`; without
/// it the largest allocation reads 0.
pub struct Tracking;

// SAFETY: every call is forwarded unchanged to the system allocator; the only addition is
// an atomic maximum, which allocates nothing.
unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's contract is passed on.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grow(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        // SAFETY: as above.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grow(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        // SAFETY: as above.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
            grow(new_size);
        }
        p
    }
}

/// Bytes allocated and not yet freed.
pub fn live_bytes() -> usize {
    LIVE.load(Ordering::Relaxed)
}

/// The most bytes live at once since the last call, which starts the next period at the
/// bytes live now (0 without [`Tracking`]).
pub fn take_peak() -> usize {
    PEAK.swap(LIVE.load(Ordering::Relaxed), Ordering::Relaxed)
}

/// The largest allocation request since the last call (0 without [`Tracking`]).
pub fn take_largest() -> usize {
    LARGEST.swap(0, Ordering::Relaxed)
}

/// One input may allocate at most this much in one request: above the largest array a
/// scene within the limits needs (the per-cell sums of the average, docs/model.md (M24); about 2 GB).
pub const MAX_SINGLE_ALLOCATION: usize = 4 << 30;

// ---------------------------------------------------------------------------------------
// Random numbers
// ---------------------------------------------------------------------------------------

/// xorshift64*: small, fast, deterministic.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed` (any value).
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in `0..n` (`n` ≥ 1).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64) < p
    }
    /// An element of `items`.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

// ---------------------------------------------------------------------------------------
// Panics
// ---------------------------------------------------------------------------------------

thread_local! {
    static FUZZING: Cell<bool> = const { Cell::new(false) };
}
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);
static HOOK: Once = Once::new();

/// Installs (once) a panic hook that records the message of every panic and stays silent
/// on the fuzzing thread; other threads keep the previous hook's output.
fn install_hook() {
    HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            let location = info
                .location()
                .map(|l| format!(" at {}:{}", l.file(), l.line()))
                .unwrap_or_default();
            let message = info
                .payload()
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| info.payload().downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "(no message)".into());
            if let Ok(mut last) = LAST_PANIC.lock() {
                *last = Some(format!("{message}{location}"));
            }
            if !FUZZING.with(Cell::get) {
                previous(info);
            }
        }));
    });
}

/// Runs `f`, turning a panic into `Err(message)`.
fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    install_hook();
    FUZZING.with(|c| c.set(true));
    let result = panic::catch_unwind(AssertUnwindSafe(f));
    FUZZING.with(|c| c.set(false));
    result.map_err(|_| {
        LAST_PANIC
            .lock()
            .ok()
            .and_then(|mut m| m.take())
            .unwrap_or_else(|| "panic".into())
    })
}

// ---------------------------------------------------------------------------------------
// Tallies
// ---------------------------------------------------------------------------------------

/// A failing input: what went wrong and the input (shortened).
#[derive(Debug, Clone)]
pub struct Finding {
    /// What is wrong.
    pub what: String,
    /// The input, at most 2000 characters.
    pub input: String,
}

/// The counts of one kind of input.
#[derive(Debug, Clone, Default)]
pub struct Tally {
    /// The kind of input.
    pub kind: String,
    /// Inputs tried.
    pub tried: u64,
    /// Inputs accepted.
    pub ok: u64,
    /// Errors by kind (SceneErrorKind or ImageError variant).
    pub errors: BTreeMap<String, u64>,
    /// Panics caught.
    pub crashes: Vec<Finding>,
    /// Errors that do not name their place, valid scenes that do not read back, images
    /// that break their invariants, allocations beyond [`MAX_SINGLE_ALLOCATION`].
    pub defects: Vec<Finding>,
    /// The slowest input's time.
    pub slowest: Duration,
    /// The slowest input (shortened).
    pub slowest_input: String,
    /// The largest single allocation of any input, bytes.
    pub largest_allocation: usize,
}

impl Tally {
    fn new(kind: &str) -> Self {
        Self {
            kind: kind.into(),
            ..Default::default()
        }
    }

    /// No crash and no defect.
    pub fn clean(&self) -> bool {
        self.crashes.is_empty() && self.defects.is_empty()
    }

    fn record(&mut self, input: &str, elapsed: Duration, outcome: Result<Outcome, String>) {
        self.tried += 1;
        if elapsed > self.slowest {
            self.slowest = elapsed;
            self.slowest_input = shorten(input, 600);
        }
        let largest = take_largest();
        self.largest_allocation = self.largest_allocation.max(largest);
        let finding = |what: String| Finding {
            what,
            input: shorten(input, 2000),
        };
        if largest > MAX_SINGLE_ALLOCATION {
            self.defects.push(finding(format!("one allocation of {largest} bytes")));
        }
        match outcome {
            Err(panic) => self.crashes.push(finding(panic)),
            Ok(Outcome::Accepted) => self.ok += 1,
            Ok(Outcome::Rejected(kind)) => *self.errors.entry(kind).or_default() += 1,
            Ok(Outcome::Defect(what)) => self.defects.push(finding(what)),
        }
    }
}

enum Outcome {
    Accepted,
    Rejected(String),
    Defect(String),
}

fn shorten(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        format!(
            "{}... ({} characters)",
            s.chars().take(n).collect::<String>(),
            s.chars().count()
        )
    }
}

/// When to stop: after `inputs` inputs of each kind or after `time` per family, whichever
/// comes first.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Inputs of each kind at most.
    pub inputs: u64,
    /// Wall time per family (scenes, images) at most.
    pub time: Duration,
}

/// The table of tallies: kind, inputs tried, Ok, errors by kind, crashes, defects, slowest
/// input and largest allocation.
pub fn table(tallies: &[Tally]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "| kind | tried | Ok | errors by kind | crashes | defects | slowest | largest allocation |"
    );
    let _ = writeln!(out, "|---|---:|---:|---|---:|---:|---:|---:|");
    for t in tallies {
        let errors: Vec<String> = t.errors.iter().map(|(k, n)| format!("{k} {n}")).collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {:.3} s | {:.1} MB |",
            t.kind,
            t.tried,
            t.ok,
            errors.join(", "),
            t.crashes.len(),
            t.defects.len(),
            t.slowest.as_secs_f64(),
            t.largest_allocation as f64 / 1e6
        );
    }
    out
}

/// The findings of the tallies, for a failure message or a report.
pub fn findings(tallies: &[Tally]) -> String {
    let mut out = String::new();
    for t in tallies {
        for (label, list) in [("crash", &t.crashes), ("defect", &t.defects)] {
            for f in list.iter().take(5) {
                let _ = writeln!(out, "[{}] {label}: {}\n--- input ---\n{}\n---", t.kind, f.what, f.input);
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------------------
// Scenes
// ---------------------------------------------------------------------------------------

/// A scratch directory for the images the scenes read, removed on drop.
pub struct Scratch(PathBuf);

impl Scratch {
    /// A fresh directory named after `tag`.
    pub fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("immergrow-fuzz-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let _ = std::fs::create_dir_all(&dir);
        Self(dir)
    }
    /// The directory.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The shipped scenes (`examples/scenes/*.toml`) and built-in ones, one using `image`.
pub fn seed_scenes(image: &Path) -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).collect())
        .unwrap_or_default();
    files.retain(|p| p.extension().is_some_and(|e| e == "toml"));
    files.sort();
    let mut seeds: Vec<String> = files.iter().filter_map(|f| std::fs::read_to_string(f).ok()).collect();
    let image = image.display().to_string().replace('\\', "/");
    seeds.extend([
        SYMMETRY_ONLY.to_string(),
        format!(
            "[mesh]\nmin = [-0.6, -0.6, -0.6]\nmax = [0.6, 0.6, 0.6]\ncells = [6, 6, 6]\n[geometry]\nshape = \"image\"\n\
             path = \"{image}\"\nthreshold = 0.5\nlevelset = \"average\"\naverage_order = 2\n[boundary]\nfixed = [\"z_min\"]\n"
        ),
        "[mesh]\ncells = [4, 4, 4]\ndegree = 2\n[geometry]\nshape = \"torus\"\ncenter = [0.6, 0.6, 0.6]\n\
         major_radius = 0.4\nminor_radius = 0.15\n[boundary.surface]\nmethod = \"penalty\"\n\
         displacement = [\"0\", \"0.01*t*x\", \"0\"]\n[solver]\nreuse_factor = true\nfactor_precision = \"single\"\n\
         [stages]\ntargets = [0.5, 1.0]\n"
            .to_string(),
        "[mesh]\ncells = [5, 5, 5]\n[geometry]\nshape = \"difference\"\nparts = [\n  { shape = \"box\", min = [0, 0, 0], \
         max = [1, 1, 1] },\n  { shape = \"cylinder\", point = [0.5, 0.5, 0], axis = [0, 0, 1], radius = 0.2 },\n]\n\
         [boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[contact]\nmethod = \"augmented_lagrangian\"\n\
         tolerance = 1e-5\n[[contact.obstacles]]\nshape = \"plane\"\npoint = [0, 0, 1.1]\nnormal = [0, 0, -1]\n\
         [solver]\nlinear = \"cholesky\"\nfactor_precision = \"single\"\nline_search = \"energy\"\n"
            .to_string(),
    ]);
    seeds
}

const SYMMETRY_ONLY: &str = "[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n";

/// Numbers that break code: zeros, signs, extremes of f64, integers past u32 and i64.
const EXTREME_NUMBERS: &[&str] = &[
    "0",
    "-1",
    "1",
    "2",
    "3",
    "0.0",
    "-0.0",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "5e-324",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "4294967296",
    "4294967295",
    "18446744073709551615",
    "9223372036854775807",
    "-9223372036854775808",
    "1e12",
    "1000000000000",
    "100000",
    "65536",
    "256",
    "33",
    "64",
    "2.5",
    "1e-16",
    "0.5",
    "31",
    "32",
    "12",
    "13",
];

/// Strings of every selector and a few that are none.
const NAMES: &[&str] = &[
    "sphere",
    "ellipsoid",
    "box",
    "cylinder",
    "torus",
    "plane",
    "union",
    "intersection",
    "difference",
    "image",
    "nodal",
    "average",
    "exact",
    "saye",
    "octree",
    "indicator",
    "neo_hookean",
    "nearly_incompressible",
    "reference",
    "intermediate",
    "prescribed",
    "isotropic",
    "fibre",
    "nitsche",
    "penalty",
    "ghost_penalty",
    "alpha",
    "none",
    "auto",
    "cholesky",
    "lu",
    "cg",
    "petsc",
    "residual",
    "energy",
    "growth",
    "double",
    "single",
    "consistent",
    "lumped",
    "augmented_lagrangian",
    "pointwise",
    "projected",
    "gamg",
    "hypre",
    "mumps",
    "x_min",
    "x_max",
    "y_min",
    "y_max",
    "z_min",
    "z_max",
    "w_max",
    "",
    " ",
    "ü",
    "\\u0000",
    "1 + 0.3*r",
    "1 +",
    "t",
    "-1",
    "log(x)",
    "1/0",
    "sqrt(-1)",
    "out",
    "/nonexistent/file.nii",
];

/// Box faces, and one that is none.
const FACES: &[&str] = &["x_min", "x_max", "y_min", "y_max", "z_min", "z_max", "w_max", "x_min "];

/// Every section's keys, with the kind of value each takes.
const GRAMMAR: &[(&str, &[(&str, Value)])] = &[
    (
        "mesh",
        &[
            ("min", Value::Vector),
            ("max", Value::Vector),
            ("cells", Value::Cells),
            ("degree", Value::Small),
            ("dilatation", Value::Name),
        ],
    ),
    (
        "geometry",
        &[
            ("shape", Value::Name),
            ("levelset", Value::Name),
            ("average_order", Value::Small),
            ("exact_degree", Value::Small),
            ("center", Value::Vector),
            ("radius", Value::Number),
            ("semi_axes", Value::Vector),
            ("min", Value::Vector),
            ("max", Value::Vector),
            ("point", Value::Vector),
            ("axis", Value::Vector),
            ("normal", Value::Vector),
            ("major_radius", Value::Number),
            ("minor_radius", Value::Number),
            ("parts", Value::Parts),
            ("path", Value::Name),
            ("threshold", Value::Number),
        ],
    ),
    (
        "quadrature",
        &[
            ("method", Value::Name),
            ("order", Value::Small),
            ("depth", Value::Small),
        ],
    ),
    (
        "material",
        &[
            ("model", Value::Name),
            ("lambda", Value::Number),
            ("mu", Value::Number),
            ("kappa", Value::Number),
            ("energy", Value::Name),
        ],
    ),
    (
        "growth",
        &[
            ("law", Value::Name),
            ("kind", Value::Name),
            ("theta", Value::Expression),
            ("fibre", Value::Vector),
        ],
    ),
    ("boundary", &[("symmetry", Value::Faces), ("fixed", Value::Faces)]),
    (
        "boundary.surface",
        &[
            ("method", Value::Name),
            ("displacement", Value::Expressions),
            ("penalty", Value::Number),
        ],
    ),
    (
        "stabilization",
        &[
            ("method", Value::Name),
            ("gamma", Value::Number),
            ("alpha", Value::Number),
        ],
    ),
    (
        "solver",
        &[
            ("load_steps", Value::Steps),
            ("tolerance", Value::Number),
            ("max_iterations", Value::Small),
            ("linear", Value::Name),
            ("line_search", Value::Name),
            ("reuse_factor", Value::Bool),
            ("factor_precision", Value::Name),
            ("predictor", Value::Name),
        ],
    ),
    (
        "solver.petsc",
        &[
            ("preconditioner", Value::Name),
            ("rtol", Value::Number),
            ("max_iterations", Value::Small),
            ("reuse_factor", Value::Number),
        ],
    ),
    (
        "solver.petsc.options",
        &[
            ("pc_gamg_threshold", Value::Number),
            ("ksp_type", Value::Name),
            ("-pc_type", Value::Name),
        ],
    ),
    (
        "output",
        &[("dir", Value::Name), ("vtk", Value::Bool), ("probes", Value::Probes)],
    ),
    (
        "contact",
        &[
            ("method", Value::Name),
            ("penalty", Value::Number),
            ("tolerance", Value::Number),
            ("max_updates", Value::Small),
        ],
    ),
    (
        "[contact.obstacles]",
        &[
            ("shape", Value::Name),
            ("center", Value::Vector),
            ("radius", Value::Number),
            ("point", Value::Vector),
            ("normal", Value::Vector),
        ],
    ),
    (
        "stages",
        &[
            ("count", Value::Small),
            ("targets", Value::Targets),
            ("mass", Value::Name),
        ],
    ),
];

/// The kinds of value of the grammar.
#[derive(Debug, Clone, Copy)]
enum Value {
    Number,
    Small,
    Steps,
    Cells,
    Vector,
    Name,
    Bool,
    Expression,
    Expressions,
    Faces,
    Parts,
    Probes,
    Targets,
}

fn number(rng: &mut Rng) -> String {
    match rng.below(4) {
        0 => rng.pick(EXTREME_NUMBERS).to_string(),
        1 => format!("{}", rng.below(20)),
        _ => format!("{:.3}", rng.uniform(-2.0, 2.0)),
    }
}

fn small(rng: &mut Rng) -> String {
    if rng.chance(0.15) {
        rng.pick(EXTREME_NUMBERS).to_string()
    } else {
        rng.below(8).to_string()
    }
}

fn vector(rng: &mut Rng) -> String {
    match rng.below(10) {
        0 => format!("[{}, {}]", number(rng), number(rng)),
        1 => format!("[{}, {}, {}, {}]", number(rng), number(rng), number(rng), number(rng)),
        2 => "[]".into(),
        3 => format!("[\"{}\", 0, 0]", rng.pick(NAMES)),
        _ => format!("[{}, {}, {}]", number(rng), number(rng), number(rng)),
    }
}

/// A growth expression: mostly valid, some broken, some deeply nested.
fn expression(rng: &mut Rng) -> String {
    let atoms = ["x", "y", "z", "r", "t", "pi", "1", "0.3", "2", "1e308", "0"];
    let functions = ["sqrt", "exp", "log", "sin", "cos", "tan", "abs", "tanh"];
    match rng.below(12) {
        0 => rng.pick(NAMES).to_string(),
        1 => {
            let depth = 1 + rng.below(200);
            format!("1 + {}r{}", "(".repeat(depth), ")".repeat(depth))
        }
        2 => {
            let depth = 1 + rng.below(200);
            format!("{}1", "-".repeat(depth))
        }
        3 => {
            let depth = 1 + rng.below(120);
            format!("{}1", "1^".repeat(depth))
        }
        4 => {
            let n = 1 + rng.below(2000);
            format!("1{}", " + 0*r".repeat(n))
        }
        _ => {
            let mut e = String::from("1");
            for _ in 0..1 + rng.below(6) {
                let atom = rng.pick(&atoms).to_string();
                let term = if rng.chance(0.3) {
                    format!("{}({atom})", rng.pick(&functions))
                } else {
                    atom
                };
                let op = rng.pick(&[" + ", " - ", "*", "/", "^", " + 0.1*"]);
                e = format!("{e}{op}{term}");
            }
            e
        }
    }
}

fn value(rng: &mut Rng, kind: Value, image: &str, depth: usize) -> String {
    match kind {
        Value::Number => number(rng),
        Value::Small => small(rng),
        Value::Steps => {
            if rng.chance(0.2) {
                rng.pick(EXTREME_NUMBERS).to_string()
            } else {
                (1 + rng.below(6)).to_string()
            }
        }
        Value::Cells => {
            if rng.chance(0.2) {
                format!("[{}, {}, {}]", rng.pick(EXTREME_NUMBERS), small(rng), small(rng))
            } else {
                format!("[{}, {}, {}]", 1 + rng.below(8), 1 + rng.below(8), 1 + rng.below(8))
            }
        }
        Value::Vector => vector(rng),
        Value::Name => {
            if rng.chance(0.1) {
                format!("\"{image}\"")
            } else {
                format!("\"{}\"", rng.pick(NAMES))
            }
        }
        Value::Bool => rng.pick(&["true", "false", "1", "\"yes\""]).to_string(),
        Value::Expression => format!("\"{}\"", expression(rng)),
        Value::Expressions => {
            let n = if rng.chance(0.9) { 3 } else { rng.below(5) };
            let list: Vec<String> = (0..n).map(|_| format!("\"{}\"", expression(rng))).collect();
            format!("[{}]", list.join(", "))
        }
        Value::Faces => {
            let n = rng.below(5);
            let list: Vec<String> = (0..n).map(|_| format!("\"{}\"", rng.pick(FACES))).collect();
            format!("[{}]", list.join(", "))
        }
        Value::Parts => {
            let n = rng.below(4);
            let list: Vec<String> = (0..n).map(|_| part(rng, image, depth + 1)).collect();
            format!("[{}]", list.join(", "))
        }
        Value::Probes => {
            let n = rng.below(4);
            let list: Vec<String> = (0..n).map(|_| vector(rng)).collect();
            format!("[{}]", list.join(", "))
        }
        Value::Targets => {
            let n = rng.below(5);
            let list: Vec<String> = (0..n).map(|_| number(rng)).collect();
            format!("[{}]", list.join(", "))
        }
    }
}

/// An inline CSG part, nested at most a few levels (deep nesting has its own mutation).
fn part(rng: &mut Rng, image: &str, depth: usize) -> String {
    let shapes = [
        "sphere",
        "ellipsoid",
        "box",
        "cylinder",
        "torus",
        "plane",
        "union",
        "intersection",
        "difference",
        "image",
    ];
    let shape = *rng.pick(&shapes);
    let keys: &[(&str, Value)] = GRAMMAR[1].1;
    let mut fields = vec![format!("shape = \"{shape}\"")];
    for _ in 0..rng.below(4) {
        let (key, kind) = rng.pick(keys);
        if *key == "parts" && depth > 3 {
            continue;
        }
        if *key == "shape" || fields.iter().any(|f| f.starts_with(&format!("{key} ="))) {
            continue;
        }
        fields.push(format!("{key} = {}", value(rng, *kind, image, depth)));
    }
    if shape == "image" && rng.chance(0.8) {
        fields.push(format!("path = \"{image}\""));
        fields.push("threshold = 0.5".into());
    }
    format!("{{ {} }}", fields.join(", "))
}

/// A `key = value` line of the grammar's `section`.
fn grammar_line(rng: &mut Rng, section: usize, image: &str) -> String {
    let (_, keys) = GRAMMAR[section];
    let (key, kind) = rng.pick(keys);
    format!("{key} = {}", value(rng, *kind, image, 0))
}

/// A scene from scratch: sections of the grammar with some of their keys.
fn grammar_scene(rng: &mut Rng, image: &str) -> String {
    let mut text = String::new();
    if rng.chance(0.6) {
        text.push_str(SYMMETRY_ONLY);
    }
    let mut used = vec![false; GRAMMAR.len()];
    for _ in 0..1 + rng.below(6) {
        let s = rng.below(GRAMMAR.len());
        if used[s] && !GRAMMAR[s].0.starts_with('[') {
            continue;
        }
        used[s] = true;
        let (name, keys) = GRAMMAR[s];
        if name == "boundary" && text.starts_with(SYMMETRY_ONLY) {
            continue;
        }
        let _ = writeln!(text, "[{name}]");
        let mut written: Vec<&str> = Vec::new();
        for _ in 0..rng.below(keys.len() + 1) {
            let (key, kind) = rng.pick(keys);
            if written.contains(key) {
                continue;
            }
            written.push(key);
            let _ = writeln!(text, "{key} = {}", value(rng, *kind, image, 0));
        }
    }
    text
}

/// The byte ranges of the numbers in `text`.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let starts =
            bytes[i].is_ascii_digit() && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric() && bytes[i - 1] != b'_');
        if starts {
            let start = if i > 0 && bytes[i - 1] == b'-' { i - 1 } else { i };
            let mut j = i;
            while j < bytes.len()
                && (bytes[j].is_ascii_digit()
                    || matches!(bytes[j], b'.' | b'e' | b'E' | b'_')
                    || (matches!(bytes[j], b'+' | b'-') && matches!(bytes[j - 1], b'e' | b'E')))
            {
                j += 1;
            }
            spans.push((start, j));
            i = j;
        } else {
            i += 1;
        }
    }
    spans
}

/// The byte ranges of the double-quoted strings (one line, no escapes) in `text`.
fn string_spans(text: &str) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut open: Option<usize> = None;
    for (i, c) in text.char_indices() {
        match (c, open) {
            ('"', None) => open = Some(i),
            ('"', Some(s)) => {
                spans.push((s, i + 1));
                open = None;
            }
            ('\n', Some(_)) => open = None,
            _ => {}
        }
    }
    spans
}

fn replace_range(text: &str, (a, b): (usize, usize), with: &str) -> String {
    format!("{}{with}{}", &text[..a], &text[b..])
}

/// A char boundary at or before `i`.
fn boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// One random mutation of `text`; `others` gives lines to splice in.
fn mutate(rng: &mut Rng, text: &str, others: &[String], image: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    match rng.below(15) {
        0 if !text.is_empty() => {
            // Flip a bit of one byte (kept valid UTF-8: scene files are text).
            let mut bytes = text.as_bytes().to_vec();
            let i = rng.below(bytes.len());
            bytes[i] ^= 1 << rng.below(7);
            String::from_utf8(bytes).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
        }
        1 if !text.is_empty() => {
            let a = boundary(text, rng.below(text.len()));
            let b = boundary(text, a + 1 + rng.below(8));
            replace_range(text, (a, b.max(a)), "")
        }
        2 => {
            let at = boundary(text, rng.below(text.len() + 1));
            let c = rng.pick(&[
                "[", "]", "{", "}", "=", "\"", ",", ".", "#", "\n", "'", "-", "+", "e", "0", "9", " ", "\\", "ü", "\t",
                "[[", "]]",
            ]);
            replace_range(text, (at, at), c)
        }
        3 if !lines.is_empty() => {
            let i = rng.below(lines.len());
            let mut l = lines.clone();
            l.remove(i);
            l.join("\n") + "\n"
        }
        4 if !lines.is_empty() => {
            let i = rng.below(lines.len());
            let mut l = lines.clone();
            l.insert(i, lines[i]);
            l.join("\n") + "\n"
        }
        5 if lines.len() > 1 => {
            let (i, j) = (rng.below(lines.len()), rng.below(lines.len()));
            let mut l = lines.clone();
            l.swap(i, j);
            l.join("\n") + "\n"
        }
        6 => {
            // Splice a line of another scene.
            let other = rng.pick(others);
            let other_lines: Vec<&str> = other.lines().collect();
            if other_lines.is_empty() {
                return text.to_string();
            }
            let line = rng.pick(&other_lines);
            let mut l = lines.clone();
            l.insert(rng.below(l.len() + 1), line);
            l.join("\n") + "\n"
        }
        7 | 8 => {
            let spans = number_spans(text);
            if spans.is_empty() {
                return text.to_string();
            }
            let span = *rng.pick(&spans);
            let with: &str = rng.pick::<&str>(EXTREME_NUMBERS);
            replace_range(text, span, with)
        }
        9 => {
            let spans = string_spans(text);
            if spans.is_empty() {
                return text.to_string();
            }
            let span = *rng.pick(&spans);
            let with = if rng.chance(0.5) {
                format!("\"{}\"", rng.pick(NAMES))
            } else {
                format!("\"{}\"", expression(rng))
            };
            replace_range(text, span, &with)
        }
        10 => {
            // A key = value line of the grammar, at a random line.
            let section = rng.below(GRAMMAR.len());
            let line = grammar_line(rng, section, image);
            let mut l = lines.clone();
            l.insert(rng.below(l.len() + 1), &line);
            l.join("\n") + "\n"
        }
        11 => {
            // A whole section of the grammar.
            let s = rng.below(GRAMMAR.len());
            let mut extra = format!("[{}]\n", GRAMMAR[s].0);
            for _ in 0..1 + rng.below(3) {
                extra.push_str(&grammar_line(rng, s, image));
                extra.push('\n');
            }
            format!("{text}\n{extra}")
        }
        12 => deep_nesting(rng, text),
        13 if !text.is_empty() => text[..boundary(text, rng.below(text.len()))].to_string(),
        _ => {
            // Replace a value (after `= `) by one of another kind.
            let spans: Vec<usize> = text.match_indices("= ").map(|(i, _)| i + 2).collect();
            if spans.is_empty() {
                return text.to_string();
            }
            let at = *rng.pick(&spans);
            let end = text[at..].find('\n').map_or(text.len(), |e| at + e);
            let kinds = [
                Value::Number,
                Value::Vector,
                Value::Name,
                Value::Bool,
                Value::Expression,
                Value::Cells,
                Value::Parts,
            ];
            let kind = *rng.pick(&kinds);
            let v = value(rng, kind, image, 0);
            replace_range(text, (at, end), &v)
        }
    }
}

/// Deep nesting: of arrays, inline tables, expressions or CSG parts.
fn deep_nesting(rng: &mut Rng, text: &str) -> String {
    let most = if rng.chance(0.5) { 100 } else { 2000 };
    let depth = 1 + rng.below(most);
    let extra = match rng.below(5) {
        0 => format!("[mesh]\ncells = {}8{}\n", "[".repeat(depth), "]".repeat(depth)),
        1 => format!("[output]\ndir = {}1{}\n", "{ a = ".repeat(depth), " }".repeat(depth)),
        2 => format!("[growth]\ntheta = \"{}r{}\"\n", "(".repeat(depth), ")".repeat(depth)),
        3 => format!("[growth]\ntheta = \"{}r{}\"\n", "sin(".repeat(depth), ")".repeat(depth)),
        _ => {
            let depth = depth.min(200);
            let open = "{ shape = \"union\", parts = [".repeat(depth);
            let close = "] }".repeat(depth);
            format!("[geometry]\nshape = \"union\"\nparts = [{open}{{ shape = \"sphere\" }}{close}]\n")
        }
    };
    // On a scene that has no such section (else the key would be a duplicate), or appended.
    if rng.chance(0.7) {
        format!("{SYMMETRY_ONLY}{extra}")
    } else {
        format!("{text}\n{extra}")
    }
}

/// The path segments of an error key: `a.b[1].c` → `a`, `b`, `[1]`, `c`.
fn key_segments(key: &str) -> Vec<String> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let mut rest = part;
        if let Some(i) = rest.find('[') {
            out.push(rest[..i].to_string());
            rest = &rest[i..];
            while let Some(end) = rest.find(']') {
                out.push(rest[..=end].to_string());
                rest = &rest[end + 1..];
            }
        } else {
            out.push(rest.to_string());
        }
    }
    out.retain(|s| !s.is_empty());
    out
}

/// Whether the file writes `key` or a table (or array) that holds it.
fn written(doc: &toml::Table, key: &str) -> bool {
    let segments = key_segments(key);
    let Some(first) = segments.first() else { return false };
    let Some(mut value) = doc.get(first.as_str()) else {
        return false;
    };
    for s in &segments[1..] {
        let next = if let Some(index) = s.strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
            index
                .parse::<usize>()
                .ok()
                .and_then(|i| value.as_array().and_then(|a| a.get(i)))
        } else {
            value.as_table().and_then(|t| t.get(s.as_str()))
        };
        match next {
            Some(v) => value = v,
            None => return true,
        }
    }
    true
}

/// Whether a scene error names its place; `None` if it does.
fn misplaced(text: &str, e: &SceneError) -> Option<String> {
    let shown = e.to_string();
    if e.file != "fuzz.toml" || !shown.starts_with("fuzz.toml") || e.message.trim().is_empty() {
        return Some(format!("the error does not name the file or says nothing: {shown}"));
    }
    let lines = text.lines().count().max(1) as u32 + 1;
    if let Some(line) = e.line {
        if line == 0 || line > lines || e.column == Some(0) {
            return Some(format!(
                "line {line} (column {:?}) outside the file of {lines} lines: {shown}",
                e.column
            ));
        }
    }
    match e.kind {
        SceneErrorKind::Syntax => (e.line.is_none()).then(|| format!("a syntax error without a line: {shown}")),
        _ if e.key.is_empty() => Some(format!("an error without a key: {shown}")),
        _ => {
            if !shown.contains(&e.key) {
                return Some(format!("the message does not show its key: {shown}"));
            }
            let doc: Option<toml::Table> = text.parse().ok();
            match doc {
                Some(doc) if e.line.is_none() && written(&doc, &e.key) => {
                    Some(format!("no line for a key the file writes: {shown}"))
                }
                _ => None,
            }
        }
    }
}

/// Reads `text` for `purpose` and judges the outcome.
fn judge_scene(text: &str, purpose: Purpose) -> Outcome {
    match Scene::from_toml_str_for(text, "fuzz.toml", purpose) {
        Ok(scene) => {
            let written = match scene.to_toml_string() {
                Ok(w) => w,
                Err(e) => return Outcome::Defect(format!("a valid scene cannot be written: {e}")),
            };
            // A scene read for its geometry may hold NaN in sections it does not use, which
            // no scene equals: then the text written again must be the same.
            match Scene::from_toml_str_for(&written, "again.toml", purpose) {
                Ok(again) if again == scene => Outcome::Accepted,
                Ok(again)
                    if purpose == Purpose::Geometry && again.to_toml_string().ok().as_deref() == Some(&written) =>
                {
                    Outcome::Accepted
                }
                Ok(_) => Outcome::Defect(format!("the scene read back differs:\n{written}")),
                Err(e) => Outcome::Defect(format!("the written scene is rejected: {e}\n{written}")),
            }
        }
        Err(e) => match misplaced(text, &e) {
            Some(what) => Outcome::Defect(what),
            None => Outcome::Rejected(format!("{:?}", e.kind)),
        },
    }
}

fn scene_input(tally: &mut Tally, text: &str, purpose: Purpose) {
    let _ = take_largest();
    let start = Instant::now();
    let outcome = guarded(|| judge_scene(text, purpose));
    tally.record(text, start.elapsed(), outcome);
}

/// Fuzzes the scene reader from `seed` within `budget`: mutated scenes, grammar scenes and
/// scenes of damaged images.
pub fn fuzz_scenes(seed: u64, budget: Budget) -> Vec<Tally> {
    let scratch = Scratch::new(&format!("scenes-{seed}"));
    let image_path = scratch.path().join("ball.nii");
    let image = ball_image(6, 0.2);
    let _ = write_nifti(&image_path, &image);
    let image_text = image_path.display().to_string();
    let seeds = seed_scenes(&image_path);
    let mut rng = Rng::new(seed);
    let mut tallies = vec![
        Tally::new("scene mutations"),
        Tally::new("scene grammar"),
        Tally::new("image scenes"),
    ];
    let start = Instant::now();
    let mut round = 0u64;
    while start.elapsed() < budget.time && tallies.iter().any(|t| t.tried < budget.inputs) {
        round += 1;
        let purpose = if rng.chance(0.25) {
            Purpose::Geometry
        } else {
            Purpose::Run
        };
        if tallies[0].tried < budget.inputs {
            let mut text = rng.pick(&seeds).clone();
            for _ in 0..1 + rng.below(4) {
                text = mutate(&mut rng, &text, &seeds, &image_text);
            }
            scene_input(&mut tallies[0], &text, purpose);
        }
        if tallies[1].tried < budget.inputs {
            let text = grammar_scene(&mut rng, &image_text);
            scene_input(&mut tallies[1], &text, purpose);
        }
        if tallies[2].tried < budget.inputs && round % 4 == 0 {
            let file = scratch.path().join(format!(
                "damaged-{}.nii{}",
                round % 8,
                if rng.chance(0.3) { ".gz" } else { "" }
            ));
            let mut bytes = nifti_bytes(&mut rng);
            if rng.chance(0.7) {
                mutate_nifti(&mut rng, &mut bytes);
            }
            if file.extension().is_some_and(|e| e == "gz") {
                bytes = gzip(&bytes);
            }
            if std::fs::write(&file, &bytes).is_err() {
                continue;
            }
            let levelset = rng.pick(&["nodal", "average", "exact"]);
            let body = if rng.chance(0.7) {
                format!(
                    "shape = \"image\"\npath = \"{}\"\nthreshold = {}\n",
                    file.display(),
                    number(&mut rng)
                )
            } else {
                format!(
                    "shape = \"union\"\nparts = [{{ shape = \"image\", path = \"{}\", threshold = 0.5 }}, {{ shape = \"sphere\", radius = 0.1 }}]\n",
                    file.display()
                )
            };
            let text = format!(
                "[mesh]\nmin = [-1, -1, -1]\nmax = [1, 1, 1]\ncells = [{0}, {0}, {0}]\n[geometry]\nlevelset = \"{levelset}\"\n{body}[boundary]\nfixed = [\"z_min\"]\n",
                2 + rng.below(5)
            );
            scene_input(&mut tallies[2], &text, purpose);
        }
    }
    tallies
}

// ---------------------------------------------------------------------------------------
// Images
// ---------------------------------------------------------------------------------------

/// An `n`³ image of a ball (gray 1 inside, 0 outside) with voxels of `h` about the origin.
pub fn ball_image(n: usize, h: f64) -> VoxelImage {
    let origin = -0.5 * h * (n as f64 - 1.0);
    VoxelImage::from_fn([n; 3], [h; 3], [origin; 3], |x| {
        if (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt() < 0.3 * h * n as f64 {
            1.0
        } else {
            0.0
        }
    })
    .unwrap_or_else(|e| panic!("the ball image: {e}"))
}

/// Gzip of `bytes` in memory.
pub fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    let _ = encoder.write_all(bytes);
    encoder.finish().unwrap_or_default()
}

/// Offsets of the NIfTI-1 header fields (and their ends), where truncations cut.
const FIELD_BOUNDARIES: &[usize] = &[
    0, 4, 14, 32, 36, 38, 39, 40, 42, 48, 56, 68, 70, 72, 74, 76, 80, 92, 108, 112, 116, 120, 122, 123, 124, 128, 132,
    136, 140, 148, 228, 252, 254, 256, 260, 268, 280, 296, 312, 328, 344, 347, 348, 352,
];

/// Header fields a mutation sets to absurd values: (offset, width, is float).
const FIELDS: &[(usize, usize, bool)] = &[
    (0, 4, false),   // sizeof_hdr
    (40, 2, false),  // dim[0]
    (42, 2, false),  // dim[1]
    (44, 2, false),  // dim[2]
    (46, 2, false),  // dim[3]
    (48, 2, false),  // dim[4]
    (70, 2, false),  // datatype
    (72, 2, false),  // bitpix
    (76, 4, true),   // pixdim[0] (qfac)
    (80, 4, true),   // pixdim[1]
    (84, 4, true),   // pixdim[2]
    (88, 4, true),   // pixdim[3]
    (108, 4, true),  // vox_offset
    (112, 4, true),  // scl_slope
    (116, 4, true),  // scl_inter
    (252, 2, false), // qform_code
    (254, 2, false), // sform_code
    (256, 4, true),  // quatern_b
    (260, 4, true),  // quatern_c
    (264, 4, true),  // quatern_d
    (268, 4, true),  // qoffset_x
    (280, 4, true),  // srow_x[0]
    (300, 4, true),  // srow_y[1]
    (324, 4, true),  // srow_z[3]
];

const ABSURD_INTS: &[i32] = &[
    0,
    1,
    -1,
    2,
    3,
    4,
    5,
    7,
    8,
    16,
    64,
    255,
    256,
    348,
    512,
    768,
    1024,
    1280,
    32767,
    -32768,
    12345,
    1 << 20,
    i32::MAX,
    i32::MIN,
];
const ABSURD_FLOATS: &[f32] = &[
    0.0,
    -0.0,
    1.0,
    -1.0,
    348.0,
    352.0,
    347.0,
    353.5,
    1e9,
    4.3e9,
    1e30,
    -1e30,
    f32::MAX,
    f32::MIN,
    f32::MIN_POSITIVE,
    1e-45,
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    0.5,
    2.0,
];

/// A small valid NIfTI-1 file of a random type, size, byte order and geometry.
fn nifti_bytes(rng: &mut Rng) -> Vec<u8> {
    let big = rng.chance(0.3);
    let dims = [1 + rng.below(5), 1 + rng.below(5), 1 + rng.below(5)];
    let (code, size): (i16, usize) =
        *rng.pick(&[(2, 1), (256, 1), (4, 2), (512, 2), (8, 4), (768, 4), (16, 4), (64, 8)]);
    let offset = if rng.chance(0.8) { 352 } else { 352 + 16 * rng.below(4) };
    let voxels = dims[0] * dims[1] * dims[2];
    let mut b = vec![0u8; offset + voxels * size];
    let put = |b: &mut Vec<u8>, at: usize, bytes: &[u8]| b[at..at + bytes.len()].copy_from_slice(bytes);
    let i16b = |v: i16| if big { v.to_be_bytes() } else { v.to_le_bytes() };
    let i32b = |v: i32| if big { v.to_be_bytes() } else { v.to_le_bytes() };
    let f32b = |v: f32| if big { v.to_be_bytes() } else { v.to_le_bytes() };
    put(&mut b, 0, &i32b(348));
    for (n, v) in [3, dims[0] as i16, dims[1] as i16, dims[2] as i16, 1, 1, 1, 1]
        .into_iter()
        .enumerate()
    {
        put(&mut b, 40 + 2 * n, &i16b(v));
    }
    put(&mut b, 70, &i16b(code));
    put(&mut b, 72, &i16b(8 * size as i16));
    put(&mut b, 76, &f32b(if rng.chance(0.5) { 1.0 } else { -1.0 }));
    for n in 0..3 {
        put(&mut b, 80 + 4 * n, &f32b(rng.uniform(0.1, 2.0) as f32));
    }
    put(&mut b, 108, &f32b(offset as f32));
    if rng.chance(0.3) {
        put(&mut b, 112, &f32b(rng.uniform(-2.0, 2.0) as f32));
        put(&mut b, 116, &f32b(rng.uniform(-2.0, 2.0) as f32));
    }
    match rng.below(3) {
        0 => {}
        1 => {
            put(&mut b, 252, &i16b(1));
            for n in 0..3 {
                put(&mut b, 256 + 4 * n, &f32b(rng.uniform(-0.5, 0.5) as f32));
                put(&mut b, 268 + 4 * n, &f32b(rng.uniform(-1.0, 1.0) as f32));
            }
        }
        _ => {
            put(&mut b, 254, &i16b(1));
            for r in 0..3 {
                for c in 0..4 {
                    let v = if r == c {
                        rng.uniform(0.1, 1.0)
                    } else {
                        rng.uniform(-0.1, 0.1)
                    };
                    put(&mut b, 280 + 16 * r + 4 * c, &f32b(v as f32));
                }
            }
        }
    }
    put(&mut b, 344, b"n+1\0");
    for v in &mut b[offset..] {
        *v = rng.next_u64() as u8;
    }
    b
}

/// One to four damages to a NIfTI file: cuts, flips, absurd fields, swapped byte orders.
fn mutate_nifti(rng: &mut Rng, b: &mut Vec<u8>) {
    for _ in 0..1 + rng.below(4) {
        match rng.below(6) {
            0 => {
                let mut cuts: Vec<usize> = FIELD_BOUNDARIES.to_vec();
                cuts.push(b.len().saturating_sub(1));
                let at = *rng.pick(&cuts);
                b.truncate(at.min(b.len()));
            }
            1 | 2 => {
                if !b.is_empty() {
                    let i = rng.below(b.len().min(352));
                    b[i] ^= 1 << rng.below(8);
                }
            }
            3 | 4 => {
                let (at, width, float) = *rng.pick(FIELDS);
                if at + width > b.len() {
                    continue;
                }
                let big = b.len() >= 4 && i32::from_be_bytes([b[0], b[1], b[2], b[3]]) == 348;
                let bytes: Vec<u8> = match (width, float) {
                    (4, true) => {
                        let v = *rng.pick(ABSURD_FLOATS);
                        if big {
                            v.to_be_bytes().to_vec()
                        } else {
                            v.to_le_bytes().to_vec()
                        }
                    }
                    (4, false) => {
                        let v = *rng.pick(ABSURD_INTS);
                        if big {
                            v.to_be_bytes().to_vec()
                        } else {
                            v.to_le_bytes().to_vec()
                        }
                    }
                    _ => {
                        let v = *rng.pick(ABSURD_INTS) as i16;
                        if big {
                            v.to_be_bytes().to_vec()
                        } else {
                            v.to_le_bytes().to_vec()
                        }
                    }
                };
                b[at..at + width].copy_from_slice(&bytes);
            }
            _ => {
                if !b.is_empty() {
                    let i = rng.below(b.len());
                    b[i] = rng.next_u64() as u8;
                }
            }
        }
    }
}

/// Damage to a gzip stream: flipped bytes, cuts, appended garbage or members, or an
/// inflating tail of zeros.
fn mutate_gzip(rng: &mut Rng, gz: &mut Vec<u8>, plain: &[u8]) {
    match rng.below(6) {
        0 if !gz.is_empty() => {
            let i = rng.below(gz.len());
            gz[i] ^= 1 << rng.below(8);
        }
        1 => {
            let at = rng.below(gz.len() + 1);
            gz.truncate(at);
        }
        2 => gz.extend((0..1 + rng.below(64)).map(|_| rng.next_u64() as u8)),
        3 => {
            let again = gzip(plain);
            gz.extend_from_slice(&again);
        }
        4 => {
            // Much more data than the header says: a few MB of zeros from a few KB.
            let mut long = plain.to_vec();
            long.resize(plain.len() + (1 << (16 + rng.below(7))), 0);
            *gz = gzip(&long);
        }
        _ => {}
    }
}

/// Names of the header fields a bad-header message must name one of.
const HEADER_WORDS: &[&str] = &[
    "sizeof_hdr",
    "magic",
    "dim",
    "datatype",
    "bitpix",
    "vox_offset",
    "scl_",
    "pixdim",
    "spacing",
    "sform",
    "qform",
    "quaternion",
    "affine",
];

fn image_error_kind(e: &ImageError) -> &'static str {
    match e {
        ImageError::Io { .. } => "Io",
        ImageError::Decompress { .. } => "Decompress",
        ImageError::Truncated { .. } => "Truncated",
        ImageError::SizeMismatch { .. } => "SizeMismatch",
        ImageError::UnsupportedDataType { .. } => "UnsupportedDataType",
        ImageError::BadHeader { .. } => "BadHeader",
        ImageError::Invalid { .. } => "Invalid",
        ImageError::UnknownRawType { .. } => "UnknownRawType",
    }
}

/// Judges an image reader's outcome for the file `path`.
fn judge_image(path: &Path, result: Result<VoxelImage, ImageError>) -> Outcome {
    match result {
        Ok(image) => {
            let [nx, ny, nz] = image.dims();
            if image.data().len() != nx * ny * nz {
                return Outcome::Defect(format!("{} values for dims {:?}", image.data().len(), image.dims()));
            }
            let (lo, hi) = image.bounding_box();
            if lo.iter().chain(&hi).any(|v| !v.is_finite()) {
                return Outcome::Defect(format!("a bounding box {lo:?} to {hi:?}"));
            }
            let centre = std::array::from_fn(|a| 0.5 * (lo[a] + hi[a]));
            if image.sample(centre).is_some_and(|v| !v.is_finite()) && image.data().iter().all(|d| d.is_finite()) {
                return Outcome::Defect("a non-finite sample of finite data".into());
            }
            Outcome::Accepted
        }
        Err(e) => {
            let shown = e.to_string();
            let name = path.display().to_string();
            if !shown.contains(&name) {
                return Outcome::Defect(format!("the error does not name the file: {shown}"));
            }
            if matches!(e, ImageError::BadHeader { .. }) && !HEADER_WORDS.iter().any(|w| shown.contains(w)) {
                return Outcome::Defect(format!("a bad header without its field: {shown}"));
            }
            Outcome::Rejected(image_error_kind(&e).into())
        }
    }
}

fn image_input(tally: &mut Tally, path: &Path, describe: &str, read: impl FnOnce() -> Result<VoxelImage, ImageError>) {
    let _ = take_largest();
    let start = Instant::now();
    let outcome = guarded(|| judge_image(path, read()));
    tally.record(describe, start.elapsed(), outcome);
}

fn describe_bytes(bytes: &[u8]) -> String {
    let head: Vec<String> = bytes.iter().take(360).map(|b| format!("{b:02x}")).collect();
    format!("{} bytes: {}", bytes.len(), head.join(""))
}

/// A random raw layout around `dims`, sometimes absurd.
fn raw_layout(rng: &mut Rng, dims: [usize; 3]) -> RawLayout {
    let absurd = [0, 1, 2, 1 << 21, 1 << 32, usize::MAX, usize::MAX / 2, 4294967295];
    let mut layout = RawLayout {
        dims,
        spacing: [1.0; 3],
        origin: [0.0; 3],
        data_type: *rng.pick(&[
            RawType::U8,
            RawType::I8,
            RawType::U16,
            RawType::I16,
            RawType::U32,
            RawType::I32,
            RawType::F32,
            RawType::F64,
        ]),
        endian: if rng.chance(0.5) { Endian::Little } else { Endian::Big },
        header_bytes: if rng.chance(0.7) { 0 } else { rng.below(64) },
    };
    for _ in 0..rng.below(3) {
        match rng.below(5) {
            0 => layout.dims[rng.below(3)] = *rng.pick(&absurd),
            1 => layout.header_bytes = *rng.pick(&absurd),
            2 => layout.spacing[rng.below(3)] = *rng.pick(&[0.0, -1.0, f64::NAN, f64::INFINITY, 1e-300, 1e300]),
            3 => layout.origin[rng.below(3)] = *rng.pick(&[f64::NAN, f64::INFINITY, -1e308]),
            _ => {}
        }
    }
    layout
}

/// Fuzzes the NIfTI and raw readers from `seed` within `budget`.
pub fn fuzz_images(seed: u64, budget: Budget) -> Vec<Tally> {
    let scratch = Scratch::new(&format!("images-{seed}"));
    let mut rng = Rng::new(seed);
    let mut tallies = vec![Tally::new("nifti"), Tally::new("nifti.gz"), Tally::new("raw")];
    let start = Instant::now();
    // First every truncation at a header boundary of one valid file, then random damage.
    let valid = nifti_bytes(&mut rng);
    let mut cuts: Vec<usize> = FIELD_BOUNDARIES.to_vec();
    cuts.extend([valid.len() - 1, valid.len()]);
    for &cut in &cuts {
        let path = scratch.path().join("cut.nii");
        let bytes = &valid[..cut.min(valid.len())];
        if std::fs::write(&path, bytes).is_ok() {
            image_input(&mut tallies[0], &path, &describe_bytes(bytes), || read_nifti(&path));
        }
    }
    while start.elapsed() < budget.time && tallies.iter().any(|t| t.tried < budget.inputs) {
        if tallies[0].tried < budget.inputs {
            let mut bytes = nifti_bytes(&mut rng);
            mutate_nifti(&mut rng, &mut bytes);
            let path = scratch.path().join("fuzz.nii");
            if std::fs::write(&path, &bytes).is_ok() {
                image_input(&mut tallies[0], &path, &describe_bytes(&bytes), || read_nifti(&path));
            }
        }
        if tallies[1].tried < budget.inputs {
            let mut plain = nifti_bytes(&mut rng);
            if rng.chance(0.5) {
                mutate_nifti(&mut rng, &mut plain);
            }
            let mut gz = gzip(&plain);
            mutate_gzip(&mut rng, &mut gz, &plain);
            let path = scratch.path().join("fuzz.nii.gz");
            if std::fs::write(&path, &gz).is_ok() {
                image_input(
                    &mut tallies[1],
                    &path,
                    &format!("gzip of {}", describe_bytes(&plain)),
                    || read_nifti(&path),
                );
            }
        }
        if tallies[2].tried < budget.inputs {
            let dims = [1 + rng.below(6), 1 + rng.below(6), 1 + rng.below(6)];
            let layout = raw_layout(&mut rng, dims);
            let sample = match layout.data_type {
                RawType::U8 | RawType::I8 => 1,
                RawType::U16 | RawType::I16 => 2,
                RawType::U32 | RawType::I32 | RawType::F32 => 4,
                RawType::F64 => 8,
            };
            let exact = dims[0] * dims[1] * dims[2] * sample + layout.header_bytes.min(64);
            let len = match rng.below(4) {
                0 => exact.saturating_sub(1),
                1 => exact + 1,
                2 => rng.below(exact + 8),
                _ => exact,
            };
            let mut bytes: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
            let mut gz = false;
            if rng.chance(0.3) {
                let plain = bytes.clone();
                bytes = gzip(&plain);
                mutate_gzip(&mut rng, &mut bytes, &plain);
                gz = true;
            }
            let path = scratch.path().join(if gz { "fuzz.raw.gz" } else { "fuzz.raw" });
            if std::fs::write(&path, &bytes).is_ok() {
                let describe = format!("{layout:?} on {}", describe_bytes(&bytes));
                image_input(&mut tallies[2], &path, &describe, || read_raw(&path, &layout));
            }
        }
    }
    tallies
}
