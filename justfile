# Everyday commands of ddgame. Nothing here is required: each recipe is one plain command.

default:
    @just --list

# Build the release binary, target/release-static/ddgame: linked statically (glibc and libgcc's
# unwinder included), which only the final link can ask for, so `cargo rustc` gives the flag to
# that crate alone (the alias `cargo release-static`, in .cargo/config.toml). On the 2-vCPU
# benchmark VM a whole `sweep` process runs 0.91–0.98× as long as with `cargo build --release`'s
# dynamically linked target/release/ddgame (medians of paired runs, docs/benchmarks.md).
# Needs the static C library (libc.a: Debian's libc6-dev, Fedora's glibc-static); where the target
# ignores crt-static (macOS), this is the ordinary build.
build:
    cargo release-static

# Run every test.
test:
    cargo test --workspace

# Lints and formatting, as CI checks them.
lint:
    cargo fmt --all -- --check
    cargo clippy --workspace --all-targets -- -D warnings

# The main job on the bundled example.
example:
    cargo run --release -p ddgame-cli -- report testdata/paper/problem.json --t-max 50 --out-dir out/paper

# Regenerate the figures checked into docs/.
figures:
    cargo run --release -p ddgame-cli -- report testdata/paper/problem.json --t-max 50 --out-dir docs/figures > docs/figures/summary.txt

# Regenerate the paper's test data from its system.
testdata:
    cargo run --release -p ddgame-cli -- simulate testdata/paper/system.json --lengths 500 --seed 1 --range 5 --initial-state=-1,-1,-1 --keep-initial-inputs -o testdata/paper/problem.json

# Criterion benchmarks (every group, about 10 minutes; `just bench --bench sweeps` for one file).
bench *ARGS:
    cargo bench -p ddgame-benches {{ARGS}}

# Run the whole benchmark suite, the target ratios, the numpy comparison and the memory
# measurements, and rewrite docs/benchmarks.md with the numbers. The numpy baseline needs
# numpy: installed from PyPI when missing, so that a fresh machine does not skip the comparison.
bench-report *ARGS:
    python3 -c "import numpy" 2>/dev/null || python3 -m pip install --quiet numpy
    python3 benches/report.py {{ARGS}}

# Run every fuzz target for SECONDS each (nightly toolchain and cargo-fuzz).
fuzz SECONDS="600":
    for t in $(cd fuzz && cargo +nightly fuzz list); do (cd fuzz && cargo +nightly fuzz run "$t" -- -max_total_time={{SECONDS}}); done
