#!/usr/bin/env python3
"""The service benchmark of mugl-serve (issue 3, "Speed"), in one run.

Starts two mugl-server processes on 127.0.0.1 with the published weights, one
with dynamic batching (the defaults: --max_batch_size=64,
--max_batch_delay_us=0) and one with --max_batch_size=1, and drives them
with mugl-loadgen over loopback:

  1. single-motion requests from 64 concurrent clients (closed loop),
  2. count=16 requests from 16 concurrent streams (closed loop),
  3. single-motion requests in an open loop at half the rate scenario 1
     saturated at with batching, for its p99;

and, on the batching server's HTTP listener (--http_address; issue 13), the
same over HTTP/1.1 keep-alive (mugl-loadgen --protocol http): scenario 2 with
NDJSON and with length-delimited protobuf responses, scenarios 1 and 3 with
NDJSON. The HTTP NDJSON / gRPC ratio for count=16 is printed at the end.

Each measurement is repeated (--repeat) with the two servers interleaved, and
the table shows medians. Prints one table and the targets met or missed:
count=16 streams >= 5000 motions/s; batching never loses (dynamic >=
max_batch_size=1 in motions/s at every load run on both) and gains at
saturation (dynamic > max_batch_size=1 at the load with the most motions in
flight, count=16 from 16 streams); p99 at half saturation < 20 ms; HTTP
count=16 NDJSON >= 0.7 of gRPC's motions/s and protobuf framing >= 1.0 of
it; HTTP p99 at half saturation < 20 ms.

  bench/serve/run_serve_bench.py                 # after scripts/build
  bench/serve/run_serve_bench.py --build-dir build-client --repeat 5

Needs: the built mugl-server and mugl-loadgen, and
weights/mugl-official-199.mugl (scripts/fetch-weights). Standard library
only. The servers are stopped (SIGTERM) when it ends.
"""

import argparse
import json
import os
import resource
import signal
import statistics
import subprocess
import sys
import time
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def start_server(binary, checkpoint, extra):
    args = [binary, "--checkpoint=" + checkpoint, "--address=127.0.0.1:0",
            "--admin_address=127.0.0.1:0", "--metrics_host=127.0.0.1",
            "--metrics_port=0", "--http_address=127.0.0.1:0"] + extra
    process = subprocess.Popen(args, stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True)
    deadline = time.time() + 120
    while time.time() < deadline:
        line = process.stdout.readline()
        if not line:
            break
        if line.startswith("mugl-server listening port="):
            fields = dict(f.split("=") for f in line.split()[2:])
            process.metrics_port = int(fields["metrics_port"])
            process.http_target = "127.0.0.1:%s" % fields["http_port"]
            return process, "127.0.0.1:%s" % fields["port"]
    process.kill()
    sys.exit("mugl-server did not start: " + " ".join(args))


def binaries(build_dir, checkpoint):
    """mugl-server and mugl-loadgen under build_dir; exits if anything is
    missing."""
    server_bin = os.path.join(build_dir, "server", "mugl-server")
    loadgen_bin = os.path.join(build_dir, "client", "loadgen", "mugl-loadgen")
    for path in (server_bin, loadgen_bin, checkpoint):
        if not os.path.exists(path):
            sys.exit("missing %s (scripts/build, scripts/fetch-weights)" % path)
    return server_bin, loadgen_bin


def stop_servers(processes):
    """SIGTERM to each server, then waits (kills one that hangs)."""
    for process in processes:
        process.send_signal(signal.SIGTERM)
    for process in processes:
        try:
            process.wait(timeout=60)
        except subprocess.TimeoutExpired:
            process.kill()


def cpu_seconds(pid):
    """User + system CPU seconds a process has used so far."""
    with open("/proc/%d/stat" % pid) as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def scrape(port):
    """Sums of the server's histograms: {name_sum: v, name_count: v}."""
    with urllib.request.urlopen("http://127.0.0.1:%d/metrics" % port,
                                timeout=10) as response:
        text = response.read().decode()
    values = {}
    for line in text.splitlines():
        if line.startswith("#") or not line.strip():
            continue
        name, value = line.rsplit(" ", 1)
        if name.endswith("_sum") or name.endswith("_count"):
            values[name] = values.get(name, 0.0) + float(value)
    return values


def server_stats(before, after):
    """Mean batch size, model-call and queue-wait times between scrapes."""
    def delta(name):
        return after.get(name, 0.0) - before.get(name, 0.0)
    calls = max(delta("mugl_model_call_duration_seconds_count"), 1)
    waits = max(delta("mugl_queue_wait_seconds_count"), 1)
    return {"mean_batch": delta("mugl_batch_size_sum") / calls,
            "model_call_ms": 1e3 * delta(
                "mugl_model_call_duration_seconds_sum") / calls,
            "queue_wait_ms": 1e3 * delta("mugl_queue_wait_seconds_sum") / waits,
            "model_seconds": delta("mugl_model_call_duration_seconds_sum")}


def loadgen(binary, target, args, server):
    server_pid = server.pid
    command = [binary, "--target", target, "--json", "--quiet"] + args
    children_before = resource.getrusage(resource.RUSAGE_CHILDREN)
    server_before = cpu_seconds(server_pid)
    metrics_before = scrape(server.metrics_port)
    result = subprocess.run(command, stdout=subprocess.PIPE, text=True)
    server_cpu = cpu_seconds(server_pid) - server_before
    stats = server_stats(metrics_before, scrape(server.metrics_port))
    children_after = resource.getrusage(resource.RUSAGE_CHILDREN)
    client_cpu = (children_after.ru_utime - children_before.ru_utime +
                  children_after.ru_stime - children_before.ru_stime)
    if result.returncode not in (0, 1) or not result.stdout:
        sys.exit("mugl-loadgen failed: " + " ".join(command))
    report = json.loads(result.stdout)
    # Cores busy during the run (warm-up included): the server's and the
    # load generator's.
    wall = report["elapsed_seconds"] + options_warmup[0]
    report["server_cores"] = server_cpu / wall
    report["client_cores"] = client_cpu / wall
    report["server"] = stats
    # Share of the server's CPU time spent inside model calls.
    report["server"]["model_share"] = stats["model_seconds"] / max(
        server_cpu, 1e-9)
    if not report["clean"]:
        print("warning: tally not clean: %s" % json.dumps(
            {k: report[k] for k in ("requests", "motions", "errors_by_code")}),
              file=sys.stderr)
    return report


options_warmup = [0.0]


def median(values):
    return statistics.median(values) if values else float("nan")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--build-dir", default=os.path.join(ROOT, "build"))
    parser.add_argument("--checkpoint", default=os.path.join(
        ROOT, "weights", "mugl-official-199.mugl"))
    parser.add_argument("--duration", type=float, default=8.0,
                        help="seconds per measurement")
    parser.add_argument("--warmup", type=float, default=1.5,
                        help="seconds of unreported load before each")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json-out", help="also write every report here")
    options = parser.parse_args()
    options_warmup[0] = options.warmup

    server_bin, loadgen_bin = binaries(options.build_dir, options.checkpoint)

    load_before = os.getloadavg()
    servers = {}
    try:
        servers["dynamic"] = start_server(server_bin, options.checkpoint, [])
        servers["off"] = start_server(server_bin, options.checkpoint,
                                      ["--max_batch_size=1"])
        timing = ["--duration", str(options.duration),
                  "--warmup", str(options.warmup)]
        scenarios = {
            "single": ["--concurrency", "64", "--count", "1"] + timing,
            "stream16": ["--concurrency", "16", "--count", "16"] + timing,
        }
        load_names = {"single": "1 motion/request, 64 clients",
                      "stream16": "count=16, 16 streams"}

        def in_flight(scenario):
            """Motions a closed-loop scenario keeps asked for at once."""
            args = scenarios[scenario]
            return (int(args[args.index("--concurrency") + 1]) *
                    int(args[args.index("--count") + 1]))

        # (scenario, transport): the gRPC rows on both servers, the HTTP
        # rows on the batching one.
        http_ndjson = ["--protocol", "http", "--http-framing", "ndjson"]
        http_protobuf = ["--protocol", "http", "--http-framing", "protobuf"]
        runs = [("single", "dynamic", []), ("single", "off", []),
                ("single", "http ndjson", http_ndjson),
                ("stream16", "dynamic", []), ("stream16", "off", []),
                ("stream16", "http ndjson", http_ndjson),
                ("stream16", "http protobuf", http_protobuf)]
        reports = {}

        def run(key, server_name, args, rep):
            process, grpc_target = servers[server_name]
            target = grpc_target if "--protocol" not in args else \
                process.http_target
            print("run %d/%d: %s, %s" % (rep + 1, options.repeat, key[0],
                                         key[1]), file=sys.stderr)
            reports.setdefault(key, []).append(
                loadgen(loadgen_bin, target, args, process))

        for rep in range(options.repeat):
            for scenario, transport, extra in runs:
                server_name = "off" if transport == "off" else "dynamic"
                run((scenario, transport), server_name,
                    scenarios[scenario] + extra, rep)

        # Open loop at half of each protocol's own saturated rate.
        half = median([r["requests_per_second"]
                       for r in reports[("single", "dynamic")]]) / 2
        half_http = median([r["requests_per_second"]
                            for r in reports[("single", "http ndjson")]]) / 2
        for rep in range(options.repeat):
            run(("half", "dynamic"), "dynamic",
                ["--rate", "%.1f" % half, "--count", "1"] + timing, rep)
            run(("half", "http ndjson"), "dynamic",
                ["--rate", "%.1f" % half_http, "--count", "1"] + timing +
                http_ndjson, rep)
    finally:
        stop_servers([process for process, _ in servers.values()])
    load_after = os.getloadavg()

    def row(key):
        runs = reports[key]
        return (median([r["motions_per_second"] for r in runs]),
                median([r["requests_per_second"] for r in runs]),
                median([r["latency_ms"]["p50"] for r in runs]),
                median([r["latency_ms"]["p99"] for r in runs]),
                median([r["time_to_first_motion_ms"]["p50"] for r in runs]),
                median([r["server_cores"] for r in runs]),
                median([r["client_cores"] for r in runs]),
                median([r["server"]["mean_batch"] for r in runs]),
                median([r["server"]["model_call_ms"] for r in runs]),
                median([r["server"]["queue_wait_ms"] for r in runs]),
                sum(r["requests"]["failed"] for r in runs))

    labels = {
        ("single", "dynamic"): "1 motion/request, 64 clients   dynamic",
        ("single", "off"): "1 motion/request, 64 clients   max_batch_size=1",
        ("stream16", "dynamic"): "count=16, 16 streams           dynamic",
        ("stream16", "off"): "count=16, 16 streams           max_batch_size=1",
        ("half", "dynamic"): "1 motion, open loop %6.0f/s   dynamic" % half,
        ("single", "http ndjson"):
            "HTTP 1 motion/request, 64 conns  NDJSON",
        ("stream16", "http ndjson"):
            "HTTP count=16, 16 streams        NDJSON",
        ("stream16", "http protobuf"):
            "HTTP count=16, 16 streams        protobuf",
        ("half", "http ndjson"):
            "HTTP 1 motion, open loop %6.0f/s NDJSON" % half_http,
    }
    print("mugl-serve service benchmark: %d x %.0f s per row (medians), "
          "loopback, %d cores" % (options.repeat, options.duration,
                                  os.cpu_count()))
    print("%-48s %9s %7s %7s %7s %7s %6s %6s %6s %7s %7s %6s" % (
        "scenario", "motions/s", "req/s", "p50 ms", "p99 ms", "1st p50",
        "server", "client", "batch", "call ms", "wait ms", "errors"))
    for key, label in labels.items():
        print("%-48s %9.0f %7.0f %7.2f %7.2f %7.2f %6.2f %6.2f %6.1f %7.2f "
              "%7.2f %6d" % ((label,) + row(key)))
    print("1st p50: time to first motion. server, client: cores busy (CPU "
          "seconds per second, warm-up included). batch, call ms, wait ms: "
          "the server's mean motions per model call, model-call duration and "
          "queue wait (its Prometheus histograms). gRPC rows without HTTP "
          "in the label; HTTP rows on the dynamic-batching server.")

    def met(ok):
        return "met" if ok else "MISSED"

    stream = row(("stream16", "dynamic"))[0]
    p99_half = row(("half", "dynamic"))[3]
    # Batching against none at each closed-loop load run on both servers,
    # the lightest first; the highest load (most motions in flight) is
    # where the servers saturate.
    loads = sorted((scenario for scenario, transport, _ in runs
                    if transport == "off"), key=in_flight)
    gains = [(load_names[scenario], row((scenario, "dynamic"))[0],
              row((scenario, "off"))[0]) for scenario in loads]
    print("targets: count=16 streams %.0f motions/s (>= 5000: %s); p99 at "
          "half saturation %.2f ms (< 20: %s)" % (
              stream, met(stream >= 5000), p99_half, met(p99_half < 20)))
    print("batching targets: dynamic / max_batch_size=1 motions/s %s; never "
          "loses (>= 1.00 at every load: %s); gains at saturation (> 1.00 "
          "at %s: %s)" % (
              ", ".join("%.2f (%s)" % (batched / max(unbatched, 1e-9), label)
                        for label, batched, unbatched in gains),
              met(all(batched >= unbatched for _, batched, unbatched in gains)),
              gains[-1][0], met(gains[-1][1] > gains[-1][2])))
    ndjson = row(("stream16", "http ndjson"))[0]
    protobuf = row(("stream16", "http protobuf"))[0]
    p99_half_http = row(("half", "http ndjson"))[3]
    print("HTTP targets: count=16 NDJSON / gRPC %.2f (>= 0.70: %s), protobuf "
          "/ gRPC %.2f (>= 1.00: %s); HTTP p99 at half saturation %.2f ms "
          "(< 20: %s)" % (
              ndjson / max(stream, 1e-9), met(ndjson >= 0.7 * stream),
              protobuf / max(stream, 1e-9), met(protobuf >= stream),
              p99_half_http, met(p99_half_http < 20)))
    print("load average (1, 5, 15 min): before %.2f %.2f %.2f, after "
          "%.2f %.2f %.2f" % (load_before + load_after))
    if options.json_out:
        with open(options.json_out, "w") as out:
            json.dump({"%s/%s" % k: v for k, v in reports.items()}, out,
                      indent=1)


if __name__ == "__main__":
    main()
