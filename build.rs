//! Links Debian's OpenBLAS (`libopenblas-dev`, installed by
//! `scripts/ensure-deps.sh`): Clarabel's SDP support calls BLAS and LAPACK
//! through the `blas`/`lapack` crates, and `optimize::conic` calls
//! `openblas_set_num_threads`. Debian's libopenblas carries LAPACK as well.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rustc-link-lib=dylib=openblas");
}
