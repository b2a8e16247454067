//! Builds the C shim over Debian's libsimavr (packages simavr, libsimavr-dev) and links it
//! (the shared libsimavr brings its own libelf).
fn main() {
    println!("cargo:rerun-if-changed=shim.c");
    cc::Build::new()
        .file("shim.c")
        .include("/usr/include/simavr")
        .warnings(true)
        .compile("tbsim");
    println!("cargo:rustc-link-lib=simavr");
}
