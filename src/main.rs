fn main() {
    std::process::exit(toc_studio::cli::main());
}
