# Everyday commands of ddgame. Nothing here is required: each recipe is one plain command.

default:
    @just --list

# Build the release binary, target/release/ddgame. Linked statically (glibc and libgcc's
# unwinder included), which only the final link can ask for: a whole `sweep` process runs about
# 0.9× as long as the dynamically linked `cargo build` binary's (docs/benchmarks.md). Where the
# target ignores crt-static, this is the ordinary build.
build:
    cargo rustc --release -p ddgame-cli --bin ddgame -- -C target-feature=+crt-static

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
