#!/usr/bin/env python3
"""Runs the benchmark suite and writes docs/benchmarks.md (`just bench-report`).

Steps, all in one go on this machine:
  1. criterion: `cargo bench -p ddgame-benches` (every group), read back from target/criterion;
  2. the targets as in-process ratios: `cargo run --release -p ddgame-benches --example targets`;
  3. whole-process wall time of `ddgame sweep --method backward` against the numpy baseline
     (alternating runs, fastest of each);
  4. peak resident memory of the largest cases (`/usr/bin/time -v`);
  5. log-log fits of the cost exponents;
then the document. Options: --skip-criterion (reuse target/criterion), --quick (fewer rounds),
--out PATH.
Only the standard library is needed; the numpy baseline needs numpy (threadpoolctl optional).
"""
import argparse
import datetime
import glob
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
CRITERION = TARGET / "criterion"
NUMPY_SCRIPT = ROOT.parent / "shared" / "bench" / "numpy_baseline.py"
PROBLEM = "testdata/paper/problem.json"


def sh(cmd, **kw):
    return subprocess.run(cmd, shell=True, check=True, text=True, capture_output=True, cwd=ROOT, **kw).stdout


def try_sh(cmd):
    try:
        return sh(cmd).strip()
    except Exception as e:  # noqa: BLE001
        return f"unavailable ({e.__class__.__name__})"


# ---------------------------------------------------------------- machine


def machine():
    lscpu = try_sh("lscpu")
    field = lambda k: next((l.split(":", 1)[1].strip() for l in lscpu.splitlines() if l.startswith(k + ":")), "?")
    mem = try_sh("free -g | awk '/Mem:/ {print $2}'")
    lock = (ROOT / "Cargo.lock").read_text()
    faer_v = re.search(r'name = "faer"\nversion = "([^"]+)"', lock)
    crit_v = re.search(r'name = "criterion"\nversion = "([^"]+)"', lock)
    ws = (ROOT / "Cargo.toml").read_text()
    faer_line = next((l for l in ws.splitlines() if l.startswith("faer =")), "?")
    feats = re.search(r"features = \[([^\]]*)\]", faer_line)
    return {
        "cpu": field("Model name"),
        "cores": field("CPU(s)"),
        "threads_per_core": field("Thread(s) per core"),
        "l2": field("L2 cache"),
        "l3": field("L3 cache"),
        "avx512": "avx512f" in lscpu,
        "memory_gib": mem,
        "kernel": platform.release(),
        "rustc": try_sh("rustc --version"),
        "faer": faer_v.group(1) if faer_v else "?",
        "faer_features": feats.group(1).replace('"', "") if feats else "?",
        "criterion": crit_v.group(1) if crit_v else "?",
        "load": try_sh("cat /proc/loadavg"),
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
    }


# ---------------------------------------------------------------- criterion


def run_criterion():
    if CRITERION.exists():
        shutil.rmtree(CRITERION)
    t0 = time.time()
    subprocess.run("cargo bench -p ddgame-benches", shell=True, check=True, cwd=ROOT)
    return time.time() - t0


def read_criterion():
    """{full_id: {mean, median, lo, hi (seconds), elements}}"""
    out = {}
    for bj in glob.glob(str(CRITERION / "**" / "new" / "benchmark.json"), recursive=True):
        b = json.load(open(bj))
        est = json.load(open(Path(bj).parent / "estimates.json"))
        thr = b.get("throughput") or {}
        out[b["full_id"]] = {
            "mean": est["mean"]["point_estimate"] * 1e-9,
            "lo": est["mean"]["confidence_interval"]["lower_bound"] * 1e-9,
            "hi": est["mean"]["confidence_interval"]["upper_bound"] * 1e-9,
            "median": est["median"]["point_estimate"] * 1e-9,
            "elements": thr.get("Elements"),
        }
    return out


# ---------------------------------------------------------------- targets example


def run_targets(quick):
    sh("cargo build --release -p ddgame-benches --example targets --example peak_memory")
    exe = TARGET / "release" / "examples" / "targets"
    out = subprocess.run([str(exe)] + (["--quick"] if quick else []), check=True, text=True,
                         capture_output=True, cwd=ROOT).stdout
    return [json.loads(l) for l in out.splitlines() if l.startswith("{")]


# ---------------------------------------------------------------- whole process


def numpy_env():
    env = dict(os.environ)
    env.pop("OPENBLAS_CORETYPE", None)
    env.pop("OPENBLAS_L2_SIZE", None)
    return env


def numpy_kernel(env):
    code = ("import numpy, json\n"
            "try:\n import threadpoolctl; info = threadpoolctl.threadpool_info()\n"
            "except ImportError: info = 'threadpoolctl not installed'\n"
            "print(json.dumps({'numpy': numpy.__version__, 'blas': info}))")
    r = subprocess.run([sys.executable, "-c", code], env=env, text=True, capture_output=True)
    try:
        return json.loads(r.stdout)
    except json.JSONDecodeError:
        return {"numpy": "unavailable", "blas": r.stderr.strip()[-200:]}


def wall(cmd, env=None, timeout=None):
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd, env=env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, None
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"{cmd} exited {r.returncode}")
    return dt, r.stdout


def whole_process(quick):
    """numpy (1 BLAS thread, and the default threads) against `ddgame sweep --method backward`.

    Rounds alternate: numpy once, then each ddgame binary ten times, interleaved. The ratio uses
    the faster numpy configuration. The default-threads run is cut off at 5× the single-thread
    time."""
    # Both binaries: the release binary (`just build`, linked statically) is what the ratio uses,
    # and `cargo build`'s dynamically linked one is timed beside it.
    sh("cargo build --release -p ddgame-cli")
    sh("cargo release-static")  # the alias in .cargo/config.toml, as `just build` runs it
    exe = str(TARGET / "release-static" / "ddgame")
    dynamic = str(TARGET / "release" / "ddgame")
    env = numpy_env()
    env1 = dict(env, OPENBLAS_NUM_THREADS="1")
    kernel = numpy_kernel(env)
    rows = []
    if not NUMPY_SCRIPT.exists() or kernel.get("numpy") == "unavailable":
        return kernel, rows
    for t_max in (50, 100):
        rounds = 2 if (quick or t_max == 100) else 3
        args = ["sweep", PROBLEM, "--t-max", str(t_max), "--method", "backward", "--quiet"]
        theirs = [sys.executable, str(NUMPY_SCRIPT), PROBLEM, "--t-max", str(t_max)]
        tn, tn_inner, td, tdyn = [], [], [], []

        pairs = [(exe, td), (dynamic, tdyn)]

        def ddgame_runs():
            # Ten: a process of milliseconds is moved by any other work on the shared machine, so its
            # fastest run takes more samples to find than numpy's run of seconds.
            for _ in range(10):
                pairs.reverse()  # each binary runs first as often as the other
                for binary, times in pairs:
                    times.append(wall([binary] + args)[0])

        for _ in range(rounds):
            dt, out = wall(theirs, env1)
            tn.append(dt)
            tn_inner.append(json.loads(out)["seconds"])
            ddgame_runs()
        limit = 5 * min(tn)
        tdef, _ = wall(theirs, env, timeout=limit)
        ddgame_runs()
        best = min(tn) if tdef is None else min(min(tn), tdef)
        rows.append({"t_max": t_max, "numpy": best, "numpy_1thread": min(tn), "numpy_sweep": min(tn_inner),
                     "numpy_default_threads": tdef, "numpy_default_limit": limit,
                     "ddgame": min(td), "ddgame_median": sorted(td)[len(td) // 2],
                     "ddgame_dynamic": min(tdyn), "ddgame_dynamic_median": sorted(tdyn)[len(tdyn) // 2],
                     "runs": (len(tn), len(td))})
    return kernel, rows


# ---------------------------------------------------------------- memory


def peak_rss(cmd):
    r = subprocess.run(["/usr/bin/time", "-v"] + cmd, cwd=ROOT, text=True, capture_output=True)
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr)
    w = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", r.stderr)
    return (int(m.group(1)) / 1024 if m else float("nan")), (w.group(1) if w else "?")


def memory():
    if not Path("/usr/bin/time").exists():
        return []
    ex = str(TARGET / "release" / "examples" / "peak_memory")
    exe = str(TARGET / "release" / "ddgame")
    cases = [
        ("large game inputs only (data, predictors)", [ex, "fixture-large"]),
        ("large game: Algorithm 1, T = 200 (N = 8, m = 8, p = 4)", [ex, "large-solve"]),
        ("10⁶ samples: data only", [ex, "data-1e6"]),
        ("10⁶ samples: predictors, L = 50", [ex, "predictors-1e6"]),
        ("backward_gains T = 1..150 (paper, 500 samples)", [ex, "backward-150"]),
        ("`ddgame sweep --t-max 150 --method backward` (whole CLI)",
         [exe, "sweep", PROBLEM, "--t-max", "150", "--method", "backward", "--quiet", "-o", "/dev/null"]),
        ("`ddgame sweep --t-max 150` (window, whole CLI)",
         [exe, "sweep", PROBLEM, "--t-max", "150", "--quiet", "-o", "/dev/null"]),
    ]
    return [(name, *peak_rss(cmd)) for name, cmd in cases]


# ---------------------------------------------------------------- fits


def fit(xs, ys):
    """Least-squares slope of log y against log x."""
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    n = len(lx)
    mx, my = sum(lx) / n, sum(ly) / n
    sxx = sum((a - mx) ** 2 for a in lx)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sxx if sxx > 0 else float("nan")


# ---------------------------------------------------------------- document


def fmt_t(s):
    if s is None or s != s:
        return "–"
    if s < 1e-6:
        return f"{s * 1e9:.0f} ns"
    if s < 1e-3:
        return f"{s * 1e6:.1f} µs"
    if s < 1:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.2f} s"


def gflops(c, key):
    e = c.get(key)
    if not e or not e["elements"]:
        return "–"
    return f"{e['elements'] / e['mean'] * 1e-9:.2f}"


def write(doc_path, mach, crit, suite_seconds, targets, kernel, proc, mem):
    L = []
    w = L.append
    w("# Benchmarks")
    w("")
    w("Numbers of the criterion suite in `benches/` (package `ddgame-benches`), the targets measured")
    w("as ratios in one process, the whole `ddgame` process against the numpy transcription of")
    w("Algorithm 1, and peak memory. Everything here is regenerated by one command:")
    w("")
    w("```sh")
    w("just bench-report          # = python3 benches/report.py (writes this file)")
    w("```")
    w("")
    w("Single parts: `cargo bench -p ddgame-benches` (criterion, all groups; `--bench predictors|algorithm1|sweeps|oracle`"
      " for one file), `cargo run --release -p ddgame-benches --example targets` (the target ratios),")
    w("`cargo run --release -p ddgame-benches --example peak_memory -- MODE` under `/usr/bin/time -v`.")
    w("")
    w("## Machine")
    w("")
    w("| | |")
    w("| --- | --- |")
    w(f"| CPU | {mach['cpu']} ({mach['cores']} cores, {mach['threads_per_core']} thread per core, AVX-512: {'yes' if mach['avx512'] else 'no'}), L2 {mach['l2']}, L3 {mach['l3']} |")
    w(f"| memory | {mach['memory_gib']} GiB |")
    w(f"| OS kernel | Linux {mach['kernel']} (KVM guest) |")
    w(f"| rustc | {mach['rustc']} |")
    w(f"| faer | {mach['faer']}, features `{mach['faer_features']}` (default features off; no `nightly`) |")
    w(f"| criterion | {mach['criterion']} |")
    w(f"| profile | `release`/`bench`: opt-level 3, codegen-units 4, debug = 1 |")
    w(f"| run | {mach['date']}; load average at start `{mach['load']}` |")
    w("")
    w("The machine is a shared 2-core VM: absolute times move with whatever else runs, so every target")
    w("below is a ratio of two measurements taken in alternating rounds of one process, the fastest")
    w("round of each side counting. Criterion's means (with their 95 % intervals) are in the tables.")
    if suite_seconds:
        w(f"The criterion suite took {suite_seconds / 60:.1f} min of wall time in this run.")
    w("")

    # Targets
    w("## Targets")
    w("")
    w("| target | measured | goal | |")
    w("| --- | --- | --- | --- |")
    T = {t["name"]: t for t in targets}

    def trow(label, key, shown, goal):
        t = T.get(key)
        if not t:
            return
        ok = "pass" if t["pass"] else "**fail**"
        if goal == "report":
            ok = ""
        w(f"| {label} | {shown(t)} | {goal} | {ok} |")

    trow("Predictors::new vs a fresh SVD per stage (paper, T = 100)", "predictors_one_qr_vs_svd_per_stage",
         lambda t: f"{fmt_t(t['a'])} vs {fmt_t(t['b'])}: **{t['ratio']:.0f}×** faster", "report")
    trow("predictors, 10⁶ samples, L = 50, vs one thin QR of the same matrix (rayon)", "predictors_1e6_vs_thin_qr_par",
         lambda t: f"{fmt_t(t['a'])} vs {fmt_t(t['b'])}: **{t['ratio']:.2f}×** the QR", "≤ 3×")
    trow("the same, faer sequential", "predictors_1e6_vs_thin_qr_seq",
         lambda t: f"{fmt_t(t['a'])} vs {fmt_t(t['b'])}: **{t['ratio']:.2f}×** the QR", "≤ 3×")
    trow("large game solve vs faer `matmul` (sequential)", "large_solve_vs_matmul_seq",
         lambda t: f"{t['a']:.2f} vs {t['b']:.2f} GFLOP/s: **{100 * t['ratio']:.0f} %**", "≥ 30 %")
    trow("large game solve vs faer triangular matmul (sequential)", "large_solve_vs_upper_matmul_seq",
         lambda t: f"{t['a']:.2f} vs {t['b']:.2f} GFLOP/s: {100 * t['ratio']:.0f} %", "report")
    trow("large game solve vs faer `matmul` (`Par::rayon(2)`)", "large_solve_vs_matmul_rayon2",
         lambda t: f"{t['a']:.2f} vs {t['b']:.2f} GFLOP/s: **{100 * t['ratio']:.0f} %**", "≥ 30 %")
    trow("large game solve vs faer triangular matmul (`Par::rayon(2)`)", "large_solve_vs_upper_matmul_rayon2",
         lambda t: f"{t['a']:.2f} vs {t['b']:.2f} GFLOP/s: {100 * t['ratio']:.0f} %", "report")
    for tm, goal in ((50, "report"), (150, "≥ 100×"), (400, "≥ 1000×")):
        trow(f"window vs backward gains, T = 1..{tm}", f"window_vs_backward_{tm}",
             lambda t: f"{fmt_t(t['a'])} vs {fmt_t(t['b'])}: **{t['ratio']:.0f}×**", goal)
    trow("window gains, T = 1..164 (t_limit of the paper's 500 samples)", "window_164",
         lambda t: f"**{fmt_t(t['a'])}**", "< 1 ms")
    trow("backward T = 1..150, two threads vs one", "threads_backward_150",
         lambda t: f"{fmt_t(t['a'])} vs {fmt_t(t['b'])}: **{t['ratio']:.2f}×**", "≥ 1.8×")
    trow("backward T = 1..50, two threads vs one", "threads_backward_50",
         lambda t: f"{fmt_t(t['a'])} vs {fmt_t(t['b'])}: **{t['ratio']:.2f}×**", "≥ 1.7×")
    for r in proc:
        ratio = r["numpy"] / r["ddgame"]
        goal = 300 if r["t_max"] == 50 else 1000
        ok = "pass" if ratio >= goal else "**fail**"
        w(f"| whole process, `sweep --t-max {r['t_max']} --method backward` (release binary) vs numpy baseline | "
          f"{fmt_t(r['ddgame'])} vs {fmt_t(r['numpy'])}: **{ratio:.0f}×** | ≥ {goal}× | {ok} |")
    w("")
    w("What each ratio compares:")
    w("")
    for t in targets:
        w(f"- `{t['name']}`: {t['what']}.")
    w("")

    # Criterion tables
    def table(title, rows, note=None):
        w(f"### {title}")
        w("")
        if note:
            w(note)
            w("")
        w("| case | size | time (mean) | 95 % interval | rate |")
        w("| --- | --- | --- | --- | --- |")
        for label, size, key, rate in rows:
            e = crit.get(key)
            if not e:
                continue
            w(f"| {label} | {size} | {fmt_t(e['mean'])} | {fmt_t(e['lo'])} – {fmt_t(e['hi'])} | {rate(e)} |")
        w("")

    gf = lambda e: f"{e['elements'] / e['mean'] * 1e-9:.2f} GFLOP/s" if e["elements"] else "–"
    per_h = lambda e: f"{e['elements'] / e['mean']:.3g} horizons/s"
    none = lambda e: "–"
    w("## Criterion results")
    w("")
    table("Predictors (paper data, 500 samples, T_max = 100)", [
        ("`Predictors::new` (one QR)", "L = 102, 398 columns", "predictors_paper_T100/new_one_qr", none),
        ("`Predictors::per_stage_svd` (SVD per t)", "100 SVDs", "predictors_paper_T100/per_stage_svd", none),
    ])
    rows = []
    for n in (1000, 10000, 100000):
        for d in (10, 50, 200):
            rows.append((f"`Predictors::new`, {n} samples", f"{n + 1 - d} × {4 * d}", f"data_layer/predictors/len{n}_L{d}", gf))
            rows.append((f"`hankel_transposed`, {n} samples", f"{n + 1 - d} × {4 * d}", f"data_layer/hankel/len{n}_L{d}",
                         lambda e: f"{e['elements'] * 8 / e['mean'] * 1e-9:.2f} GB/s written"))
    rows += [
        ("`Predictors::new`, 10⁶ samples", "999951 × 200", "data_layer_1e6_L50/predictors", gf),
        ("faer `qr_in_place`, same matrix", "999951 × 200", "data_layer_1e6_L50/thin_qr", gf),
        ("`hankel_transposed`, 10⁶ samples", "999951 × 200", "data_layer_1e6_L50/hankel",
         lambda e: f"{e['elements'] * 8 / e['mean'] * 1e-9:.2f} GB/s written"),
    ]
    table("Data layer: Hankel matrix + thin QR + predictors", rows,
          "Rate: the flops of the thin QR of the columns × 4L matrix (2·k²(c − k/3)), the dominant term; "
          "`hankel_transposed` shows the bytes it writes.")
    table("Rank report (`RankReport::analyze`: order, lag, T_limit by bisection)", [
        (f"{n} samples", "", f"rank_report/{n}", none) for n in (250, 500, 1000, 2000)])
    table("Algorithm 1, paper example (2000 samples)", [
        (f"T = {t}", f"d_T = {8 + 2 * (t - 1)}", f"solve_paper/{t}", gf) for t in (10, 50, 150, 400)],
        "Rate: `ddgame_backward::solve_flops` per second.")
    grid = []
    for n in (2, 4, 8, 16):
        for mi in (1, 2):
            for p in (2, 8):
                for ti in (2, 4):
                    m = n * mi
                    grid.append((f"N = {n}, m_i = {mi}, p = {p}, T_ini = {ti}", f"d_T = {ti * (m + p) + 24 * m}",
                                 f"solve_grid_T25/N{n}_m{mi}_p{p}_ti{ti}", gf))
    table("Algorithm 1, grid at T = 25 (random games, n = min(6, T_ini·p))", grid)
    table("Large game (N = 8, m_i = 1, p = 4, n = 6, T_ini = 3, T = 200) and faer's matmul", [
        ("solve, `Par::Seq`", "d_T = 1628", "solve_large/seq", gf),
        ("solve, `Par::rayon(2)`", "d_T = 1628", "solve_large/rayon2", gf),
        ("faer upper-triangular matmul, seq", "1636 × 20 × 1636", "matmul_ref/upper_seq/1636", gf),
        ("faer `matmul`, seq", "1636 × 20 × 1636", "matmul_ref/full_seq/1636", gf),
        ("faer upper-triangular matmul, rayon(2)", "1636 × 20 × 1636", "matmul_ref/upper_rayon2/1636", gf),
        ("faer `matmul`, rayon(2)", "1636 × 20 × 1636", "matmul_ref/full_rayon2/1636", gf),
        ("faer upper-triangular matmul, seq", "818 × 20 × 818", "matmul_ref/upper_seq/818", gf),
        ("faer `matmul`, seq", "818 × 20 × 818", "matmul_ref/full_seq/818", gf),
        ("faer upper-triangular matmul, rayon(2)", "818 × 20 × 818", "matmul_ref/upper_rayon2/818", gf),
        ("faer `matmul`, rayon(2)", "818 × 20 × 818", "matmul_ref/full_rayon2/818", gf),
    ], "The triangular product is the call one stage of the solver would make for P^i_t on its own "
       "(upper triangle of [Ĝᵀ | Kᵀ | Zᵀ][(QĜ)ᵀ | Zᵀ | Kᵀ]ᵀ, both factors d × k columns, k = p + 2m = 20), "
       "counted as k·d(d+1) flops; the full product of the same operands is counted as 2·k·d². The solver "
       "gathers the updates of ⌊48/k⌋ = 2 stages into one product of inner size 40, so its rate can exceed "
       "these.")
    table("Sweeps: first-stage gains of every horizon T = 1..T_max (paper, 500 samples; 400: 2000 samples)",
          [(f"`backward_gains`, T_max = {t}", "", f"gains/backward/{t}", gf) for t in (25, 50, 100, 150)]
          + [(f"`window_gains`, T_max = {t}", "", f"window/{t}", per_h) for t in (25, 50, 100, 150, 164, 400)],
          "`backward_gains` runs on the global rayon pool (2 threads); its rate is Σ_T solve_flops(T) per second.")
    table("Full sweep (gains + closed-loop costs of 1000 steps for every horizon + convergence test)", [
        (f"{meth}, T_max = {t}", "", f"sweep_full/{meth}/{t}", none) for t in (50, 150) for meth in ("window", "backward")])
    table("Backward sweep on one and two rayon threads", [
        (f"{k} thread{'s' if k > 1 else ''}, T_max = {t}", "", f"backward_threads/{k}thread/{t}", gf)
        for t in (50, 150) for k in (1, 2)])
    table("Oracle (known dynamics, paper system)", [
        ("finite horizon, T = 50", "n = 3", "oracle/finite/50", none),
        ("finite horizon, T = 400", "n = 3", "oracle/finite/400", none),
        ("infinite horizon (iterated to 1e-12)", "n = 3", "oracle/infinite", none),
    ])

    # Fits
    w("## Cost exponents")
    w("")
    w("Least-squares slopes of log(time) against log(size) from the criterion means above.")
    w("")
    w("| what | points | exponent | expected |")
    w("| --- | --- | --- | --- |")

    def fitrow(label, pts, expected):
        pts = [(x, crit[k]["mean"]) for x, k in pts if k in crit]
        if len(pts) >= 2:
            e = fit([p[0] for p in pts], [p[1] for p in pts])
            w(f"| {label} | {', '.join(str(p[0]) for p in pts)} | **{e:.2f}** | {expected} |")

    fitrow("backward sweep vs T_max", [(t, f"gains/backward/{t}") for t in (25, 50, 100, 150)],
           "→ 4 (Σ_T T³); less while d_0 = 8 dominates d")
    fitrow("window gains vs T_max", [(t, f"window/{t}") for t in (25, 50, 100, 150, 164)], "1")
    fitrow("one solve vs T (paper)", [(t, f"solve_paper/{t}") for t in (10, 50, 150, 400)], "→ 3")
    for mi in (1, 2):
        for p in (2, 8):
            for ti in (2, 4):
                fitrow(f"one solve vs N (m_i = {mi}, p = {p}, T_ini = {ti}, T = 25)",
                       [(n, f"solve_grid_T25/N{n}_m{mi}_p{p}_ti{ti}") for n in (2, 4, 8, 16)],
                       "→ 4 (N players × (p+2m)d², d ∝ m = N·m_i)")
    for d in (10, 50):
        fitrow(f"predictors vs data length (L = {d})",
               [(n, f"data_layer/predictors/len{n}_L{d}") for n in (1000, 10000, 100000)]
               + ([(1000000, "data_layer_1e6_L50/predictors")] if d == 50 else []), "1")
    fitrow("predictors vs depth L (10⁴ samples)", [(d, f"data_layer/predictors/len10000_L{d}") for d in (10, 50, 200)],
           "→ 2 (c·(4L)² QR)")
    fitrow("rank report vs data length", [(n, f"rank_report/{n}") for n in (250, 500, 1000, 2000)],
           "→ 3 (SVD of a c × ~c matrix at the deepest probe)")
    w("")

    # Whole process
    w("## Whole process against the numpy baseline")
    w("")
    w("`/work/shared/bench/numpy_baseline.py` (Algorithm 1 per horizon, one `np.linalg.pinv` per stage) against")
    w("`target/release-static/ddgame sweep testdata/paper/problem.json --t-max T --method backward --quiet` (which also checks")
    w("the data, builds the predictors, plays 1000 closed-loop steps per horizon, solves the infinite-horizon")
    w("known game and prints the JSON).")
    w("That is the release binary of `just build`, linked statically; beside it runs `target/release/ddgame`, the")
    w("same code as `cargo build --release` links it (dynamically: the loader, glibc and libgcc_s at every start).")
    w("Wall time of the whole process, alternating: each round runs numpy once and each ddgame binary ten times,")
    w("each first as often as the other; the fastest of each counts (a run of milliseconds is moved by any other")
    w("work on the shared machine, so its fastest takes more samples than numpy's run of seconds). numpy runs with `OPENBLAS_CORETYPE` and")
    w("`OPENBLAS_L2_SIZE`")
    w("unset in its command only, once with `OPENBLAS_NUM_THREADS=1` (the rounds) and once with OpenBLAS's default")
    w("threads (one run, stopped at 5× the single-thread time): on a busy 2-core machine OpenBLAS's threads spin")
    w("against each other and the default is many times slower, so the ratio is taken against the faster of the two.")
    w("")
    if kernel:
        blas = kernel.get("blas")
        if isinstance(blas, list) and blas:
            b = blas[0]
            w(f"numpy {kernel.get('numpy')}, BLAS: {b.get('internal_api')} {b.get('version')}, "
              f"kernel `{b.get('architecture')}`, {b.get('num_threads')} threads ({b.get('threading_layer')}).")
        else:
            w(f"numpy {kernel.get('numpy')}; BLAS: {blas}")
        w("")
    if proc:
        w("| T_max | numpy, 1 BLAS thread | numpy, default threads | numpy's own sweep time (1 thread) | ddgame process (fastest) | ddgame (median) | ratio (faster numpy / fastest ddgame) | `cargo build` binary (fastest, median, ratio) |")
        w("| --- | --- | --- | --- | --- | --- | --- | --- |")
        for r in proc:
            dflt = fmt_t(r['numpy_default_threads']) if r['numpy_default_threads'] else f"> {fmt_t(r['numpy_default_limit'])} (stopped)"
            dyn = f"{fmt_t(r['ddgame_dynamic'])}, {fmt_t(r['ddgame_dynamic_median'])}, {r['numpy'] / r['ddgame_dynamic']:.0f}×"
            w(f"| {r['t_max']} | {fmt_t(r['numpy_1thread'])} | {dflt} | {fmt_t(r['numpy_sweep'])} | {fmt_t(r['ddgame'])} | "
              f"{fmt_t(r['ddgame_median'])} | **{r['numpy'] / r['ddgame']:.0f}×** | {dyn} |")
        w("")

    # Memory
    if mem:
        w("## Peak resident memory")
        w("")
        w("`/usr/bin/time -v` → \"Maximum resident set size\" of one process per case "
          "(`benches/examples/peak_memory.rs` or the CLI).")
        w("")
        w("| case | peak RSS | wall time |")
        w("| --- | --- | --- |")
        for name, mb, wt in mem:
            w(f"| {name} | {mb:.0f} MiB | {wt} |")
        w("")
        w("Expected sizes: the large game's solver holds N·d_max² f64 = 8 · 1636² · 8 B = 171 MB of P^i (and")
        w("2N·d_max·40 f64 = 8 MB of gathered update factors), about what")
        w("building its predictors takes beforehand (the 2038 × 2436 Hankel matrix, its triangle and their copies), so both")
        w("phases peak near 200 MiB; the 10⁶-sample")
        w("Hankel matrix is 999951 × 200 f64 = 1.6 GB, factored in place; the backward sweep holds one solver")
        w("(2 · 308² f64 of P^i) per worker.")
        w("")

    w(notes())
    doc_path.write_text("\n".join(L) + "\n")


def notes():
    f = Path(__file__).with_name("report_notes.md")
    return f.read_text() if f.exists() else ""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--skip-criterion", action="store_true")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks.md"))
    ap.add_argument("--doc-only", action="store_true",
                    help="rewrite the document from the last run's target/bench-report.json")
    a = ap.parse_args()
    if a.doc_only:
        r = json.load(open(TARGET / "bench-report.json"))
        write(Path(a.out), r["machine"], r["criterion"], r.get("suite_seconds"), r["targets"],
              r["numpy_kernel"], r["whole_process"], [tuple(x) for x in r["memory"]])
        print(f"wrote {a.out}", file=sys.stderr)
        return
    mach = machine()
    suite = None
    if not a.skip_criterion:
        suite = run_criterion()
    crit = read_criterion()
    print(f"criterion: {len(crit)} benchmarks", file=sys.stderr)
    targets = run_targets(a.quick)
    print("targets done", file=sys.stderr)
    kernel, proc = whole_process(a.quick)
    print("whole process done", file=sys.stderr)
    mem = memory()
    print("memory done", file=sys.stderr)
    json.dump({"machine": mach, "suite_seconds": suite, "criterion": crit, "targets": targets, "numpy_kernel": kernel,
               "whole_process": proc, "memory": mem},
              open(TARGET / "bench-report.json", "w"), indent=1)
    write(Path(a.out), mach, crit, suite, targets, kernel, proc, mem)
    print(f"wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
