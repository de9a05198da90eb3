//! The `mpmsph` command (placeholder until the scene issue): runs the 1-D bar
//! compression case and prints its figures.

fn main() {
    println!("mpmsph: see `cargo run --release --example bar_compression_1d`");
}
