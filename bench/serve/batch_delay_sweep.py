#!/usr/bin/env python3
"""How --max_batch_delay_us trades latency for batch size, in one run.

Starts one mugl-server per delay on 127.0.0.1 (published weights, dynamic
batching, --max_batch_size=64) and drives each, interleaved, with
mugl-loadgen over loopback:

  single:  single-motion requests from 64 concurrent clients (closed loop),
  open:    single-motion requests in an open loop at --rate requests/s,
  stream16: count=16 requests from 16 concurrent streams (closed loop).

Prints medians over --repeat runs: motions/s, p50 and p99 latency, and the
server's mean motions per model call. This is the measurement behind the
server's default delay (docs/benchmarks.md, "Batch delay").

  bench/serve/batch_delay_sweep.py                       # 0, 200, 2000 us
  bench/serve/batch_delay_sweep.py --delays 0,500 --rate 5000 --repeat 5

Needs what run_serve_bench.py needs. Standard library only; the servers are
stopped (SIGTERM) when it ends.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run_serve_bench as bench  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--build-dir", default=os.path.join(bench.ROOT, "build"))
    parser.add_argument("--checkpoint", default=os.path.join(
        bench.ROOT, "weights", "mugl-official-199.mugl"))
    parser.add_argument("--delays", default="0,200,2000",
                        help="comma list of --max_batch_delay_us values")
    parser.add_argument("--rate", type=float, default=3400,
                        help="open-loop requests/s")
    parser.add_argument("--duration", type=float, default=6.0)
    parser.add_argument("--warmup", type=float, default=1.5)
    parser.add_argument("--repeat", type=int, default=3)
    options = parser.parse_args()
    bench.options_warmup[0] = options.warmup
    delays = [int(d) for d in options.delays.split(",")]

    server_bin, loadgen_bin = bench.binaries(options.build_dir,
                                             options.checkpoint)

    timing = ["--duration", str(options.duration),
              "--warmup", str(options.warmup)]
    scenarios = {
        "single": ["--concurrency", "64", "--count", "1"] + timing,
        "open": ["--rate", "%.1f" % options.rate, "--count", "1"] + timing,
        "stream16": ["--concurrency", "16", "--count", "16"] + timing,
    }
    load_before = os.getloadavg()
    servers = {}
    reports = {}
    try:
        for delay in delays:
            servers[delay] = bench.start_server(
                server_bin, options.checkpoint,
                ["--max_batch_delay_us=%d" % delay])
        for rep in range(options.repeat):
            for scenario, args in scenarios.items():
                for delay in delays:
                    print("run %d/%d: %s, delay %d us" % (
                        rep + 1, options.repeat, scenario, delay),
                          file=sys.stderr)
                    process, target = servers[delay]
                    reports.setdefault((scenario, delay), []).append(
                        bench.loadgen(loadgen_bin, target, args, process))
    finally:
        bench.stop_servers([process for process, _ in servers.values()])
    load_after = os.getloadavg()

    print("max_batch_delay_us sweep: %d x %.0f s per row (medians), loopback, "
          "%d cores" % (options.repeat, options.duration, os.cpu_count()))
    print("%-34s %6s %9s %7s %7s %6s %6s" % (
        "scenario", "delay", "motions/s", "p50 ms", "p99 ms", "batch",
        "errors"))
    names = {"single": "1 motion/request, 64 clients",
             "open": "1 motion, open loop %.0f/s" % options.rate,
             "stream16": "count=16, 16 streams"}
    for scenario in scenarios:
        for delay in delays:
            runs = reports[(scenario, delay)]
            print("%-34s %6d %9.0f %7.2f %7.2f %6.1f %6d" % (
                names[scenario], delay,
                bench.median([r["motions_per_second"] for r in runs]),
                bench.median([r["latency_ms"]["p50"] for r in runs]),
                bench.median([r["latency_ms"]["p99"] for r in runs]),
                bench.median([r["server"]["mean_batch"] for r in runs]),
                sum(r["requests"]["failed"] for r in runs)))
    print("load average (1, 5, 15 min): before %.2f %.2f %.2f, after "
          "%.2f %.2f %.2f" % (load_before + load_after))


if __name__ == "__main__":
    main()
