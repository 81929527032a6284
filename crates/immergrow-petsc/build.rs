//! Finds PETSc with pkg-config, reads its configuration headers and links it.
//!
//! - The integer width (`PETSC_USE_64BIT_INDICES` in petscconf.h) becomes the cfg
//!   `petsc_int64`; the declarations in src/ffi.rs follow it.
//! - Only real double-precision builds are accepted (`PETSC_USE_REAL_DOUBLE`, no complex).
//! - The version (petscversion.h) is passed as `IMMERGROW_PETSC_VERSION_MAJOR/MINOR` and
//!   checked against the library at run time.
//! - MPI (for `MPI_Comm_rank`/`MPI_Comm_size`) comes from pkg-config's `mpi`.
//!
//! `PETSC_PKG` names another pkg-config package (default `PETSc`), for instance a 64-bit build.

use std::path::PathBuf;
use std::process::Command;

fn pkg_config(args: &[&str]) -> Result<String, String> {
    let output = Command::new("pkg-config")
        .args(args)
        .output()
        .map_err(|e| format!("cannot run pkg-config ({e}); install pkg-config"))?;
    if !output.status.success() {
        return Err(format!(
            "`pkg-config {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&output.stderr).trim()
        ));
    }
    Ok(String::from_utf8_lossy(&output.stdout).trim().to_string())
}

fn define(header: &str, name: &str) -> Option<String> {
    header.lines().find_map(|line| {
        let mut words = line.split_whitespace();
        (words.next() == Some("#define") && words.next() == Some(name)).then(|| words.collect::<Vec<_>>().join(" "))
    })
}

fn link(libs: &str) {
    for flag in libs.split_whitespace() {
        if let Some(dir) = flag.strip_prefix("-L") {
            println!("cargo:rustc-link-search=native={dir}");
        } else if let Some(lib) = flag.strip_prefix("-l") {
            println!("cargo:rustc-link-lib={lib}");
        }
    }
}

fn main() {
    println!("cargo:rerun-if-env-changed=PETSC_PKG");
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");
    println!("cargo::rustc-check-cfg=cfg(petsc_int64)");
    let package = std::env::var("PETSC_PKG").unwrap_or_else(|_| "PETSc".to_string());
    let fail = |message: String| -> ! {
        panic!("immergrow-petsc: {message}\nOn Debian: apt-get install libpetsc-real3.18-dev pkg-config openmpi-bin")
    };
    let include = PathBuf::from(pkg_config(&["--variable=includedir", &package]).unwrap_or_else(|e| fail(e)));
    let conf_path = include.join("petscconf.h");
    let conf = std::fs::read_to_string(&conf_path)
        .unwrap_or_else(|e| fail(format!("cannot read {}: {e}", conf_path.display())));
    println!("cargo:rerun-if-changed={}", conf_path.display());
    if define(&conf, "PETSC_USE_REAL_DOUBLE").is_none() || define(&conf, "PETSC_USE_COMPLEX").is_some() {
        fail(format!(
            "{} is not a real double-precision PETSc build",
            conf_path.display()
        ));
    }
    if define(&conf, "PETSC_USE_64BIT_INDICES").is_some() {
        println!("cargo:rustc-cfg=petsc_int64");
    }
    let version_path = include.join("petscversion.h");
    let version = std::fs::read_to_string(&version_path)
        .unwrap_or_else(|e| fail(format!("cannot read {}: {e}", version_path.display())));
    for part in ["MAJOR", "MINOR"] {
        let value = define(&version, &format!("PETSC_VERSION_{part}"))
            .unwrap_or_else(|| fail(format!("no PETSC_VERSION_{part} in {}", version_path.display())));
        println!("cargo:rustc-env=IMMERGROW_PETSC_VERSION_{part}={value}");
    }
    link(&pkg_config(&["--libs", &package]).unwrap_or_else(|e| fail(e)));
    link(&pkg_config(&["--libs", "mpi"]).unwrap_or_else(|e| fail(e)));
}
