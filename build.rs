//! Links MuJoCo and compiles the field-accessor shim only when the `mujoco` feature is on, so the
//! core crate builds without the library installed.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    mujoco_shim();
}

#[cfg(feature = "mujoco")]
fn mujoco_shim() {
    println!("cargo:rerun-if-changed=src/sim/mujoco/shim.c");
    cc::Build::new()
        .file("src/sim/mujoco/shim.c")
        .include("/usr/include")
        .opt_level(2)
        .warnings(true)
        .compile("lipmpc_mujoco_shim");
    println!("cargo:rustc-link-lib=dylib=mujoco");
}

#[cfg(not(feature = "mujoco"))]
fn mujoco_shim() {}
