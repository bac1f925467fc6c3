//! Generates Rust bindings for libmujoco 2.2.2 (Debian's `libmujoco-dev`) with bindgen, compiles the
//! small C shim that turns MuJoCo engine errors into return codes, and links `libmujoco`.
//!
//! A missing header or libclang stops the build with one line saying what to install.

use std::path::{Path, PathBuf};
use std::process::exit;

const HEADER_DIR: &str = "/usr/include/mujoco";
const INSTALL_HINT: &str = "apt-get install -y libmujoco-dev libclang-dev";

fn fail(what: &str) -> ! {
    // `cargo:warning` is shown even when the build script fails; the panic-free exit keeps the
    // output to this single explanation.
    println!("cargo:warning=mjharness: {what}; install it with `{INSTALL_HINT}`");
    eprintln!("error: mjharness: {what}; install it with `{INSTALL_HINT}`");
    exit(1);
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src/mujoco/shim.c");
    println!("cargo:rerun-if-changed=src/mujoco/wrapper.h");

    let header = Path::new(HEADER_DIR).join("mujoco.h");
    if !header.is_file() {
        fail(&format!("MuJoCo header {} not found", header.display()));
    }

    // bindgen loads libclang at run time and panics if it cannot; turn that into the hint.
    std::panic::set_hook(Box::new(|_| {}));
    let generated = std::panic::catch_unwind(|| {
        bindgen::Builder::default()
            .header("src/mujoco/wrapper.h")
            .clang_arg("-I/usr/include")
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
        Ok(Err(err)) => fail(&format!(
            "bindgen could not parse {}: {err}",
            header.display()
        )),
        Err(_) => fail("libclang (needed by bindgen) could not be loaded"),
    };
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    if let Err(err) = bindings.write_to_file(out.join("bindings.rs")) {
        fail(&format!("could not write the generated bindings: {err}"));
    }

    cc::Build::new()
        .file("src/mujoco/shim.c")
        .include("/usr/include")
        .flag_if_supported("-std=c11")
        .warnings(true)
        .compile("mjharness_shim");

    println!("cargo:rustc-link-lib=dylib=mujoco");
}
