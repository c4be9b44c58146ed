#!/usr/bin/python3
"""Where generator_bench's fast path spends its time, stage by stage.

Runs one BM_Generate/fast case of a generator_bench binary under
`perf record --call-graph dwarf` (cpu-clock, so it works in containers),
then reads each stage function's inclusive ("children") share and turns
it into microseconds of CPU per motion with the benchmark's own CPU time.

    bench/profile_stages.py BINARY --batch 256 [--threads 1] [--repetitions 4]

Start-up is not recorded (perf's --delay, measured by a run that selects no
benchmark). Stages that are differences (the pose layer: DecodePose less the residual
blocks) are computed here; OpenBLAS's kernels carry no unwind information,
so an old binary's matrix products may show up as "not attributed".
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

# (row, symbol pattern): a stage function's inclusive share; rows in SELF are
# leaf kernels, summed over every matching symbol's own (self) share.
SELF = {"decode: matrix products (all stages)",
        "decode: activations (all stages)", "allocation (malloc/free/new)",
        "memset/memcpy", "kernel (page faults, scheduling)"}
STAGES = [
    ("whole benchmark loop", r"BM_Generate(\(|$)"),
    ("Generator::Generate", r"mugl::Generator::Generate(\(|$)"),
    ("latent sampling", r"mugl::(Generator::SampleLatent|CounterRng::Normal)"
     r"(\(|$)"),
    ("decode: all", r"mugl::FastDecoder::Decode(\(|$)"),
    ("decode: hidden", r"mugl::FastDecoder::ComputeHidden(\(|$)"),
    ("decode: length curve", r"mugl::FastDecoder::ComputeLengthCurve(\(|$)"),
    ("decode: pose (blocks + pose layer)", r"mugl::FastDecoder::DecodePose(\(|$)"),
    ("decode: residual blocks", r"mugl::FastDecoder::RunBlock(\(|$)"),
    ("decode: trajectory", r"mugl::FastDecoder::DecodeTrajectory(\(|$)"),
    ("decode: matrix products (all stages)",
     r"(mugl::MatMul(\(|$)|mugl::\(anonymous namespace\)::(Tile|MaskedTile|RowBlock"
     r"|MatMulAvx2|MatMulAvx512|MatMulScalar)"
     r"|sgemm|SGEMM)"),
    ("decode: activations (all stages)",
     r"mugl::(\(anonymous namespace\)::)?(BiasSwish|ResidualSwish"
     r"|ScalarResidualBlock|SigmoidArray|Swish8|Exp8|Swish16|Exp16"
     r"|SigmoidKernel|ExpKernel|SwishKernel|ScalarBlock8)"),
    ("motion: all (BuildMotion)", r"mugl::Generator::BuildMotion(\(|$)"),
    ("motion: 6-D to rotation", r"mugl::(Fast)?Rot6dToRotmatBatch(\(|$)"),
    ("motion: kinematics", r"mugl::ForwardKinematics(\(|$)"),
    ("motion: quaternions", r"mugl::(Fast)?RotmatToQuaternion(Batch)?(\(|$)"),
    ("allocation (malloc/free/new)",
     r"^(malloc|free|cfree|_int_malloc|_int_free|operator new|operator delete"
     r"|__libc_malloc|__libc_free|__GI___libc_malloc|__GI___libc_free"
     r"|malloc_consolidate|unlink_chunk|sysmalloc|tcache)"),
    ("memset/memcpy", r"(memset|memcpy|memmove)"),
    ("kernel (page faults, scheduling)", r"^\[k\]"),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binary")
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--repetitions", type=int, default=4)
    parser.add_argument("--frequency", type=int, default=999)
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "perf.data")
        bench_json = os.path.join(tmp, "bench.json")
        name = f"fast/batch:{args.batch}/threads:{args.threads}/"
        # Start-up (LibTorch, importing the weights) is left out of the
        # recording: perf starts sampling after it (--delay), so the leaf
        # rows below (allocation, memset, kernel) are the loop's own.
        started = time.monotonic()
        subprocess.run([args.binary, "--benchmark_filter=^$"], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        delay_ms = int((time.monotonic() - started) * 1000) + 300
        subprocess.run(
            ["perf", "record", "-q", "-e", "cpu-clock", "-F",
             str(args.frequency), f"--delay={delay_ms}",
             "--call-graph", "dwarf,16384", "-o", data,
             args.binary, f"--benchmark_filter={name}",
             f"--benchmark_repetitions={args.repetitions}",
             f"--benchmark_out={bench_json}", "--benchmark_out_format=json"],
            check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(bench_json) as f:
            runs = [b for b in json.load(f)["benchmarks"]
                    if b.get("run_type") == "iteration"]
        cpu_ns = sorted(b["cpu_time"] for b in runs)[len(runs) // 2]
        us_per_motion = cpu_ns / 1000.0 / args.batch
        report = subprocess.run(
            ["perf", "report", "-i", data, "--children", "--stdio",
             "--sort", "symbol", "-g", "none"],
            check=True, capture_output=True, text=True).stdout

    children = {}  # symbol -> inclusive %
    own = {}  # symbol -> self %
    for line in report.splitlines():
        m = re.match(r"\s+([\d.]+)%\s+([\d.]+)%\s+(\[[.k]\])\s+(.*?)\s*(-\s+-)?\s*$",
                     line)
        if m:
            symbol = m.group(4).strip()
            if m.group(3) == "[k]":
                symbol = "[k] " + symbol
            if os.environ.get("PROFILE_DEBUG"):
                print(m.group(1), symbol[:100], file=sys.stderr)
            children[symbol] = max(children.get(symbol, 0.0),
                                   float(m.group(1)))
            own[symbol] = own.get(symbol, 0.0) + float(m.group(2))
    share = {}
    for row, pattern in STAGES:
        if row in SELF:
            share[row] = sum(v for s, v in own.items() if re.search(pattern, s))
        else:
            share[row] = max([v for s, v in children.items()
                              if re.search(pattern, s)] or [0.0])
    loop = share["whole benchmark loop"] or 1.0
    derived = {
        "decode: pose layer (one-channel block + product)":
            share["decode: pose (blocks + pose layer)"]
            - share["decode: residual blocks"],
        "motion: other (trajectory, layout, frames)":
            share["motion: all (BuildMotion)"]
            - share["motion: 6-D to rotation"] - share["motion: kinematics"]
            - share["motion: quaternions"],
        "outside Generate (specs, freeing the motions)":
            loop - share["Generator::Generate"],
    }
    print(f"# {args.binary}: batch {args.batch}, {args.threads} thread(s), "
          f"{us_per_motion:.1f} us CPU a motion (median of "
          f"{len(runs)})")
    print("| stage | share of the loop | us a motion |")
    print("| --- | --- | --- |")
    for row, value in list(share.items()) + list(derived.items()):
        print(f"| {row} | {100 * value / loop:.1f}% | "
              f"{us_per_motion * value / loop:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
