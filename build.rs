// torch-sys emits no rpath: without one every binary, test and doctest fails to find
// libtorch_cpu.so at start. torch-sys exports its library folder to direct dependants.
fn main() {
    if let Ok(lib) = std::env::var("DEP_TCH_LIBTORCH_LIB") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{lib}");
    }
    println!("cargo:rerun-if-env-changed=DEP_TCH_LIBTORCH_LIB");
}
