//! Generates Rust bindings for libmujoco with bindgen, compiles the small C shim that turns MuJoCo
//! engine errors into return codes, and links `libmujoco`.
//!
//! The engine: Debian's `libmujoco-dev` (2.2.2, in /usr) by default; with `MJHARNESS_MUJOCO_DIR`
//! set, the MuJoCo installed in that prefix (`scripts/install-mujoco.sh`: `include/mujoco/*.h`,
//! `lib/libmujoco.so`), linked with an rpath so the binary runs without `LD_LIBRARY_PATH`. The
//! engine's major version is passed on as `cfg(mujoco_major = "N")`, which only
//! `src/mujoco/engine.rs` reads.
//!
//! A missing header or libclang stops the build with one line saying what to install.

use std::path::{Path, PathBuf};
use std::process::exit;

const INSTALL_HINT: &str = "apt-get install -y libmujoco-dev libclang-dev";
const PREFIX_HINT: &str = "sh scripts/install-mujoco.sh";

fn fail(what: &str, hint: &str) -> ! {
    // `cargo:warning` is shown even when the build script fails; the panic-free exit keeps the
    // output to this single explanation.
    println!("cargo:warning=mjharness: {what}; install it with `{hint}`");
    eprintln!("error: mjharness: {what}; install it with `{hint}`");
    exit(1);
}

/// `#define mjVERSION_HEADER 222` (2.2.2: 100·major + 10·minor + patch) or `4001000` (4.1.0:
/// 10⁶·major + 10³·minor + patch) in `mujoco.h`.
fn header_major(header: &Path, hint: &str) -> u32 {
    let text = std::fs::read_to_string(header)
        .unwrap_or_else(|e| fail(&format!("cannot read {}: {e}", header.display()), hint));
    let version = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("#define mjVERSION_HEADER"))
        .and_then(|v| v.trim().parse::<u32>().ok())
        .unwrap_or_else(|| {
            fail(
                &format!("{} has no mjVERSION_HEADER", header.display()),
                hint,
            )
        });
    if version >= 1_000_000 {
        version / 1_000_000
    } else {
        version / 100
    }
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/mujoco/shim.c");
    println!("cargo:rerun-if-changed=src/mujoco/wrapper.h");
    println!("cargo:rerun-if-env-changed=MJHARNESS_MUJOCO_DIR");
    println!("cargo::rustc-check-cfg=cfg(mujoco_major, values(\"2\", \"4\"))");

    let prefix = std::env::var_os("MJHARNESS_MUJOCO_DIR").map(PathBuf::from);
    let (include, hint) = match &prefix {
        Some(p) => (p.join("include"), PREFIX_HINT),
        None => (PathBuf::from("/usr/include"), INSTALL_HINT),
    };
    let header = include.join("mujoco").join("mujoco.h");
    if !header.is_file() {
        fail(
            &format!("MuJoCo header {} not found", header.display()),
            hint,
        );
    }
    println!("cargo:rerun-if-changed={}", header.display());
    let major = header_major(&header, hint);
    if !matches!(major, 2 | 4) {
        fail(
            &format!(
                "{} is MuJoCo {major}.x; mjharness reads 2.2 and 4.x",
                header.display()
            ),
            hint,
        );
    }
    println!("cargo:rustc-cfg=mujoco_major=\"{major}\"");

    // bindgen loads libclang at run time and panics if it cannot; turn that into the hint.
    std::panic::set_hook(Box::new(|_| {}));
    let generated = std::panic::catch_unwind(|| {
        bindgen::Builder::default()
            .header("src/mujoco/wrapper.h")
            .clang_arg(format!("-I{}", include.display()))
            .allowlist_function("mj_.*")
            .allowlist_function("mju_.*")
            .allowlist_function("mjh_.*")
            .allowlist_type("mj.*")
            .allowlist_var("mj.*")
            .allowlist_var("mju_user_.*")
            .rustified_enum("mjt.*")
            .derive_default(true)
            .layout_tests(false)
            .generate_comments(false)
            .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
            .generate()
    });
    let _ = std::panic::take_hook();
    let bindings = match generated {
        Ok(Ok(bindings)) => bindings,
        Ok(Err(err)) => fail(
            &format!("bindgen could not parse {}: {err}", header.display()),
            hint,
        ),
        Err(_) => fail(
            "libclang (needed by bindgen) could not be loaded",
            INSTALL_HINT,
        ),
    };
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    if let Err(err) = bindings.write_to_file(out.join("bindings.rs")) {
        fail(
            &format!("could not write the generated bindings: {err}"),
            hint,
        );
    }

    cc::Build::new()
        .file("src/mujoco/shim.c")
        .include(&include)
        .flag_if_supported("-std=c11")
        .warnings(true)
        .compile("mjharness_shim");

    if let Some(p) = &prefix {
        let lib = p.join("lib");
        if !lib.join("libmujoco.so").exists() {
            fail(&format!("{} has no libmujoco.so", lib.display()), hint);
        }
        println!("cargo:rustc-link-search=native={}", lib.display());
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", lib.display());
    }
    println!("cargo:rustc-link-lib=dylib=mujoco");
}
