//! Bakes the libtorch library folder into the binary's rpath, so that `target/release/simgrasp` runs
//! with no `LD_LIBRARY_PATH`. torch-sys is a direct dependency only to receive `DEP_TCH_LIBTORCH_LIB`.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if let Ok(lib_dir) = std::env::var("DEP_TCH_LIBTORCH_LIB") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{lib_dir}");
    }
}
