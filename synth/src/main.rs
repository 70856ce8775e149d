//! The `synth` command line; see `synth --help`.

fn main() {
    let code = synth::cli::run(
        std::env::args_os(),
        &mut std::io::stdout(),
        &mut std::io::stderr(),
    );
    std::process::exit(code);
}
