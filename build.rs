//! Links the `kuchipaku` binary as a plain, not position-independent, executable on Linux.
//!
//! A position-independent executable is relocated by the loader at every start: for this
//! binary (wgpu, egui, symphonia and the rest in one file) that is ~33,000 relocations and
//! ~560 KB of pointer tables written, 2.5 ms of every command's start-up on the CI machine
//! (`kuchipaku formants` on a short file: 4.2 → 1.6 ms of CPU, measured with `perf stat`).
//! Linked at a fixed address, the linker resolves them once. The libraries, heap and stack are
//! still placed at random; only the executable's own image is not. Other platforms, and
//! the library and tests, are linked as the toolchain does by default.

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
    let var = |k: &str| std::env::var(k).unwrap_or_default();
    if var("CARGO_CFG_TARGET_OS") == "linux" && var("CARGO_CFG_TARGET_ENV") == "gnu" {
        println!("cargo::rustc-link-arg-bins=-no-pie");
    }
}
