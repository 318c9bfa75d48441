#!/usr/bin/env python3
"""The soak's sampler and report: every --every seconds, the node's resident memory, open file
descriptors and threads (from /proc), and the plans and failures the navigator recorded since
the last sample, one CSV row each; at the end a summary (JSON, printed) and a plot.

  soak_sampler.py --pid PID --record RECORD.jsonl --out DIR [--every 10] [--for-seconds S]
                  [--settle-minutes 10]

The summary's memory growth is taken after the first --settle-minutes (allocator and caches
warm up), as the last sample's RSS minus the RSS at that point, and, since single samples swing
by several MB as goals come and go, as the rise of the least-squares line through every sample
after that point over the same span; fds and threads as min and max.
Stops at --for-seconds, on SIGINT/SIGTERM, or when the node process is gone (a crash: said so).
"""
import argparse
import csv
import json
import os
import pathlib
import signal
import statistics
import sys
import time

FIELDS = ["t_s", "rss_kb", "fds", "threads", "plans", "plan_ms_median", "plan_ms_max",
          "plan_failures", "goals_reached", "goals_failed", "node_alive"]


def proc_sample(pid):
    """(rss_kb, fds, threads) of `pid`, or None when it is gone."""
    try:
        status = pathlib.Path(f"/proc/{pid}/status").read_text()
        fds = len(os.listdir(f"/proc/{pid}/fd"))
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = dict(line.split(":", 1) for line in status.splitlines() if ":" in line)
    return int(fields["VmRSS"].split()[0]), fds, int(fields["Threads"])


def rss_trend_mb(rows):
    """The rise, in MB, of the least-squares line through `rows`' RSS over their time span."""
    pts = [(r["t_s"], r["rss_kb"] / 1024) for r in rows if r.get("rss_kb")]
    if len(pts) < 2:
        return 0.0
    mt = sum(t for t, _ in pts) / len(pts)
    mm = sum(m for _, m in pts) / len(pts)
    var = sum((t - mt) ** 2 for t, _ in pts)
    if var == 0:
        return 0.0
    slope = sum((t - mt) * (m - mm) for t, m in pts) / var
    return round(slope * (pts[-1][0] - pts[0][0]), 2)


class Record:
    """Reads the navigator's record (one JSON line per goal, plan and result) as it grows."""

    def __init__(self, path):
        self.path, self.offset, self.partial = pathlib.Path(path), 0, ""

    def new_events(self):
        if not self.path.exists():
            return []
        with self.path.open() as f:
            f.seek(self.offset)
            text = f.read()
            self.offset = f.tell()
        lines = (self.partial + text).split("\n")
        self.partial = lines.pop()
        events = []
        for line in lines:
            try:
                events.append(json.loads(line))
            except json.JSONDecodeError:
                pass
        return events


def percentile(values, p):
    if not values:
        return None
    v = sorted(values)
    return v[min(len(v) - 1, max(0, -(-p * len(v) // 100) - 1))]


def plot(rows, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = [r["t_s"] / 60 for r in rows]
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    axes[0].plot(t, [r["rss_kb"] / 1024 for r in rows])
    axes[0].set_ylabel("node RSS (MB)")
    axes[1].plot(t, [r["fds"] for r in rows], label="open fds")
    axes[1].plot(t, [r["threads"] for r in rows], label="threads")
    axes[1].legend()
    axes[2].plot(t, [r["plan_ms_median"] for r in rows], label="median")
    axes[2].plot(t, [r["plan_ms_max"] for r in rows], label="max", alpha=0.6)
    axes[2].set_ylabel("plan time per 10 s (ms)")
    axes[2].legend()
    axes[3].plot(t, [r["plans"] for r in rows], label="plans")
    axes[3].plot(t, [r["plan_failures"] for r in rows], label="refused plans")
    axes[3].set_ylabel("per sample")
    axes[3].set_xlabel("minutes")
    axes[3].legend()
    fig.tight_layout()
    fig.savefig(out, dpi=80)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pid", type=int, required=True, help="the node's process")
    ap.add_argument("--record", required=True, help="the navigator's --record file")
    ap.add_argument("--out", required=True, help="directory for soak.csv, soak.png, soak_summary.json")
    ap.add_argument("--every", type=float, default=10.0)
    ap.add_argument("--for-seconds", type=float)
    ap.add_argument("--settle-minutes", type=float, default=10.0)
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    record = Record(a.record)
    rows, all_plan_ms, crashed = [], [], False
    reached = failed = plans = refused = 0
    began = time.monotonic()
    with (out / "soak.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, FIELDS)
        writer.writeheader()
        while not stop:
            sample = proc_sample(a.pid)
            window_ms, window_fail, window_reached, window_failed = [], 0, 0, 0
            for e in record.new_events():
                if e.get("event") == "plan":
                    if e.get("error_code") == 0 and e.get("path"):
                        window_ms.append(e["planning_ms"])
                    else:
                        window_fail += 1
                elif e.get("event") == "result":
                    window_reached += bool(e.get("arrived"))
                    window_failed += not e.get("arrived")
            all_plan_ms += window_ms
            plans += len(window_ms)
            refused += window_fail
            reached += window_reached
            failed += window_failed
            row = dict(t_s=round(time.monotonic() - began, 1),
                       rss_kb=sample and sample[0], fds=sample and sample[1], threads=sample and sample[2],
                       plans=len(window_ms),
                       plan_ms_median=window_ms and round(statistics.median(window_ms), 3) or None,
                       plan_ms_max=window_ms and round(max(window_ms), 3) or None,
                       plan_failures=window_fail, goals_reached=window_reached, goals_failed=window_failed,
                       node_alive=sample is not None)
            writer.writerow(row)
            f.flush()
            if sample is None:
                crashed = True
                break
            rows.append(row)
            if a.for_seconds is not None and time.monotonic() - began >= a.for_seconds:
                break
            end = time.monotonic() + a.every
            while not stop and time.monotonic() < end:
                time.sleep(0.2)
    settled = [r for r in rows if r["t_s"] >= a.settle_minutes * 60] or rows
    summary = dict(
        minutes=round((time.monotonic() - began) / 60, 1), samples=len(rows), node_crashed=crashed,
        goals_reached=reached, goals_failed=failed, plans=plans, plans_refused=refused,
        plan_ms_median=percentile(all_plan_ms, 50), plan_ms_p95=percentile(all_plan_ms, 95),
        rss_mb_first=rows and round(rows[0]["rss_kb"] / 1024, 1),
        rss_mb_at_settle=settled and round(settled[0]["rss_kb"] / 1024, 1),
        rss_mb_last=rows and round(rows[-1]["rss_kb"] / 1024, 1),
        rss_growth_after_settle_mb=settled and round((settled[-1]["rss_kb"] - settled[0]["rss_kb"]) / 1024, 2),
        rss_trend_after_settle_mb=settled and rss_trend_mb(settled),
        rss_mb_after_settle_min_max=settled and [round(min(r["rss_kb"] for r in settled) / 1024, 1),
                                                 round(max(r["rss_kb"] for r in settled) / 1024, 1)],
        fds_min_max=rows and [min(r["fds"] for r in rows), max(r["fds"] for r in rows)],
        fds_after_settle_min_max=settled and [min(r["fds"] for r in settled), max(r["fds"] for r in settled)],
        threads_min_max=rows and [min(r["threads"] for r in rows), max(r["threads"] for r in rows)],
        threads_after_settle_min_max=settled and [min(r["threads"] for r in settled),
                                                  max(r["threads"] for r in settled)],
    )
    (out / "soak_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if rows:
        plot(rows, out / "soak.png")
    print(json.dumps(summary, indent=2))
    return 1 if crashed else 0


if __name__ == "__main__":
    sys.exit(main())
