// Link without the C runtime's start files: this program provides `_start` itself.
fn main() {
    println!("cargo:rustc-link-arg-bins=-nostartfiles");
}
