#!/usr/bin/python3
"""Motions per second delivered into a training loop by a PyTorch DataLoader
over mugl_client.torch.MotionStream (docs/python.md, "Throughput").

    PYTHONPATH=build/client/python/src /usr/bin/python3 \\
        bench/python/dataloader_bench.py --server build/server/mugl-server \\
        --checkpoint weights/mugl-official-199.mugl

starts a mugl-server on 127.0.0.1 port 0 (stopped by its PID at the end), or
use --target HOST:PORT for a running one. Each run is one pass over
--motions motions (a fresh DataLoader: worker start-up included), through
MotionLoader (--loader packed, the default) or a plain DataLoader with
collate_motions (--loader plain); the loop body touches every batch (a mean over the joints, as a model's first layer
would read them). Prints each run and the median of --runs runs.
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import signal
import statistics
import subprocess
import sys
import tempfile
import time

import torch

from mugl_client.torch import MotionLoader, MotionStream, collate_motions


def start_server(binary: str, checkpoint: str, log) -> tuple[
        subprocess.Popen, str]:
    process = subprocess.Popen(
        [binary, f"--checkpoint={checkpoint}", "--address=127.0.0.1:0",
         "--admin_address=127.0.0.1:0", "--metrics_host=127.0.0.1",
         "--metrics_port=0"], stdout=subprocess.PIPE, stderr=log, text=True)
    deadline = time.monotonic() + 60
    line = process.stdout.readline()  # printed once the model is loaded
    match = re.search(r"listening port=(\d+)", line)
    if not match or time.monotonic() > deadline:
        process.kill()
        sys.exit(f"dataloader_bench: mugl-server did not start: {line!r}")
    return process, f"127.0.0.1:{match.group(1)}"


def cpu_seconds(pid: int | None) -> float:
    """CPU time of this process and its reaped children (the DataLoader's
    workers, once joined), or of process `pid` (the server)."""
    if pid is None:
        own = resource.getrusage(resource.RUSAGE_SELF)
        kids = resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def one_run(args, target: str, run: int) -> float:
    stream = MotionStream(target, classes=args.classes,
                          num_motions=args.motions, base_seed=1 + run * 100003,
                          motions_per_request=args.motions_per_request)
    timeout = 120 if args.workers else 0
    if args.loader == "packed":
        loader = MotionLoader(stream, args.batch_size,
                              num_workers=args.workers, timeout=timeout)
    else:
        loader = torch.utils.data.DataLoader(
            stream, batch_size=args.batch_size, num_workers=args.workers,
            collate_fn=collate_motions, timeout=timeout)
    start = time.perf_counter()
    received = 0
    checksum = 0.0
    for batch in loader:
        checksum += float(batch["joints"].mean())
        received += int(batch["lengths"].numel())
    elapsed = time.perf_counter() - start
    if received != args.motions:
        sys.exit(f"dataloader_bench: {received} motions, expected "
                 f"{args.motions}")
    return received / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--target", help="a running server's host:port")
    parser.add_argument("--server", help="mugl-server binary to start")
    parser.add_argument("--checkpoint", help="checkpoint for --server")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--loader", choices=("packed", "plain"),
                        default="packed",
                        help="MotionLoader (compact arrays through the pipe)"
                        " or a plain DataLoader with collate_motions")
    parser.add_argument("--batch-size", type=int, default=64)
    parser.add_argument("--motions", type=int, default=12800)
    parser.add_argument("--motions-per-request", type=int, default=256)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--classes", nargs="+", type=int,
                        default=list(range(120)))
    args = parser.parse_args()
    if bool(args.target) == bool(args.server):
        parser.error("give --target or --server (with --checkpoint)")
    torch.set_num_threads(1)

    process = None
    log = tempfile.TemporaryFile()
    try:
        target = args.target
        if args.server:
            if not args.checkpoint:
                parser.error("--server needs --checkpoint")
            process, target = start_server(args.server, args.checkpoint, log)
        rates, client_us, server_us = [], [], []
        server_pid = process.pid if process is not None else None
        for run in range(args.runs):
            client_cpu = cpu_seconds(None)
            server_cpu = cpu_seconds(server_pid) if server_pid else 0.0
            rates.append(one_run(args, target, run))
            client_us.append((cpu_seconds(None) - client_cpu) / args.motions
                             * 1e6)
            if server_pid:
                server_us.append((cpu_seconds(server_pid) - server_cpu)
                                 / args.motions * 1e6)
            print(f"run {run + 1}: {rates[-1]:,.0f} motions/s; CPU per "
                  f"motion: client {client_us[-1]:.0f} us"
                  + (f", server {server_us[-1]:.0f} us" if server_pid
                     else ""), flush=True)
        print(f"median of {args.runs} runs: {statistics.median(rates):,.0f} "
              f"motions/s ({args.loader}, {args.workers} workers, batch "
              f"{args.batch_size}, "
              f"{args.motions} motions a run, {os.cpu_count()} cores, load "
              f"average {os.getloadavg()[0]:.1f})")
        if server_pid:
            per_motion = (statistics.median(client_us)
                          + statistics.median(server_us)) * 1e-6
            print(f"CPU-bound ceiling on {os.cpu_count()} idle cores: "
                  f"{os.cpu_count() / per_motion:,.0f} motions/s")
    finally:
        if process is not None:
            os.kill(process.pid, signal.SIGTERM)
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.kill(process.pid, signal.SIGKILL)
                process.wait(timeout=30)


if __name__ == "__main__":
    main()
