//! Links Debian's IPOPT 3.11 (coinor-libipopt-dev). Only `-lipopt` is needed: the shared
//! library pulls in MUMPS, LAPACK and BLAS itself (pkg-config asks for dev links that are absent).
fn main() {
    println!("cargo:rustc-link-lib=ipopt");
    println!("cargo:rerun-if-changed=build.rs");
}
