//! `casimir`: the command line. See `casimir --help`.

fn main() {
    std::process::exit(casimir::cli::main());
}
