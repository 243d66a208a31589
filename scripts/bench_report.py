#!/usr/bin/env python3
"""Collects the benchmark outputs of scripts/bench into results/bench.json and README.md.

  bench_report.py OUTDIR RESULTS_JSON README

Google Benchmark JSON files (bench_*.json, one per program, every repetition kept) become rows
of median, min and max over the repetitions, for the time per iteration and for the program's
counters (the batch simulator's real-time factor, throughput). latency.json
(scripts/bench-latency) and link_budget.json (scripts/bench-link-budget) are carried over as
they are and get their own tables. The README section between the BENCH markers is replaced
whole. docs/BENCHMARKS.md says what each figure measures.
"""
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

BEGIN = "<!-- BEGIN BENCH TABLE -->"
END = "<!-- END BENCH TABLE -->"

# Counters worth a column, in order of preference, with how to show them.
THROUGHPUT = [
    ("realtime_x", "× real time", 1.0),
    ("bytes_per_second", "MB/s", 1e6),
    ("items_per_second", "M items/s", 1e6),
]


def machine():
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        os_name = platform.freedesktop_os_release().get("PRETTY_NAME", platform.system())
    except (AttributeError, OSError):
        os_name = platform.system()
    try:
        compiler = subprocess.run(["c++", "--version"], capture_output=True, text=True,
                                  check=False).stdout.splitlines()[0]
    except (OSError, IndexError):
        compiler = "unknown compiler"
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "kernel": platform.release(),
        "os": os_name,
        "compiler": compiler,
        "load_average_at_report": list(os.getloadavg()),
    }


def spread(values):
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def google_benchmark(path):
    data = json.loads(path.read_text())
    runs, units, counters = {}, {}, {}
    skip = {"name", "run_name", "run_type", "repetitions", "repetition_index", "threads",
            "iterations", "real_time", "cpu_time", "time_unit", "family_index",
            "per_family_instance_index", "aggregate_name", "aggregate_unit", "error_occurred",
            "error_message"}
    for b in data.get("benchmarks", []):
        if b.get("run_type") != "iteration" or b.get("error_occurred"):
            continue
        name = b.get("run_name", b["name"])
        runs.setdefault(name, []).append(b["real_time"])
        units[name] = b.get("time_unit", "ns")
        for k, v in b.items():
            if k not in skip and isinstance(v, (int, float)):
                counters.setdefault(name, {}).setdefault(k, []).append(v)
    rows = []
    for name, times in runs.items():
        row = {"benchmark": name, "unit": units[name], "runs": len(times), **spread(times),
               "counters": {k: spread(v) for k, v in counters.get(name, {}).items()}}
        rows.append(row)
    context = data.get("context", {})
    return {"rows": rows, "date": context.get("date"), "load_avg": context.get("load_avg")}


def fmt(value):
    if value is None:
        return "—"
    if abs(value) >= 100:
        return f"{value:,.0f}"
    if abs(value) >= 10:
        return f"{value:.1f}"
    return f"{value:.3g}"


def pct(fraction):
    return f"{100 * fraction:.1f} %"


def throughput(row):
    for key, unit, scale in THROUGHPUT:
        c = row["counters"].get(key)
        if c:
            return (f"{fmt(c['median'] / scale)} [{fmt(c['min'] / scale)}, "
                    f"{fmt(c['max'] / scale)}] {unit}")
    return ""


def google_table(results):
    lines = ["| program | benchmark | median | min | max | unit | throughput: median [min, max] |",
             "|---|---|---|---|---|---|---|"]
    for program, data in sorted(results["google_benchmark"].items()):
        for r in data["rows"]:
            lines.append(f"| {program} | `{r['benchmark']}` | {fmt(r['median'])} | "
                         f"{fmt(r['min'])} | {fmt(r['max'])} | {r['unit']}/iteration | "
                         f"{throughput(r)} |")
    return lines


def goal_verdict(run, key):
    """The issue's goal in its two parts, so that a reader sees which one a run misses."""
    goal = run["goal"]
    ratio_limit = goal.get("max_ratio_to_floor", 2.0)
    p99_limit = goal.get("max_p99_us", 200.0)
    p99 = run["daemon"]["sent_to_" + key + "_us"]["p99"]
    parts = [("≤ 2× floor" if ratio_limit == 2.0 else f"≤ {ratio_limit}× floor",
              run["p99_ratio_to_floor"][key] <= ratio_limit),
             (f"< {p99_limit:.0f} µs", p99 < p99_limit)]
    if all(ok for _, ok in parts):
        return "met"
    return "; ".join(f"{name}: {'yes' if ok else '**no**'}" for name, ok in parts)


def latency_table(lat, cores):
    load = max(lat["load_average_before"][0], lat["load_average_after"][0])
    busy = (f" **The machine was busy** (load {fmt(load)} on {cores} cores): the p99 and beyond "
            "are mostly the wait for a core, the floor's too; p50 and the ratio to the floor are the "
            "figures to read." if cores and load >= 0.5 * cores else "")
    lines = ["### End-to-end latency",
             "",
             f"`scripts/bench-latency`: {lat['steps_per_rate']:,} control steps per mocap rate in "
             f"{lat['rounds']} round{'s' if lat['rounds'] != 1 else ''} (each a fresh daemon and vehicle), hoverlinkd in session with "
             "the real shim, armed and flying; the floor is a minimal forwarder (recvmsg, one write "
             "of a COMMAND-sized frame to its own pty) fed the same stream, interleaved, in the same "
             "run. From the datagram's send (sender's CLOCK_MONOTONIC just before sendto) to the "
             "COMMAND's write(2) returning, and to its first byte read on the far end of a raw, "
             "unpaced pty. Nearest-rank percentiles over all steps, µs; the p99 of each round "
             f"beside. Load average {fmt(lat['load_average_before'][0])} before, "
             f"{fmt(lat['load_average_after'][0])} after." + busy,
             "",
             "| mocap | control period | path | to | p50 | p99 | p99.9 | max | p99 of the rounds [min, max] | p99 / floor | goal: p99 ≤ 2× floor and < 200 µs |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for run in lat["runs"]:
        rate = f"{run['rate_hz']:.0f} Hz"
        period = f"{1e3 * run['control_period_s']:.2f} ms"
        for key, to, goal_key in [("sent_to_written_us", "written", "written"),
                                  ("sent_to_first_byte_us", "first byte at the far end", "first_byte")]:
            for side, label in [("daemon", "hoverlinkd (COMMAND)"), ("floor", "floor (same-size frame)")]:
                s = run[side][key]
                r = run["rounds"][side][key]["p99"]
                ratio = f"{run['p99_ratio_to_floor'][goal_key]:.2f}" if side == "daemon" else ""
                goal = goal_verdict(run, goal_key) if side == "daemon" else ""
                lines.append(f"| {rate} | {period} | {label} | {to} | {fmt(s['p50'])} | "
                             f"{fmt(s['p99'])} | {fmt(s['p99.9'])} | {fmt(s['max'])} | "
                             f"{fmt(r['median'])} [{fmt(r['min'])}, {fmt(r['max'])}] | {ratio} | {goal} |")
    lines.append("")
    notes = []
    for run in lat["runs"]:
        d = run["daemon"]["received_to_written_us"]
        k = run["floor"].get("sent_to_kernel_rx_us")
        line = run["line"]
        notes.append(
            f"- {run['rate_hz']:.0f} Hz: the daemon's own part (NatNet read completed → write "
            f"returned) p50 {fmt(d['p50'])}, p99 {fmt(d['p99'])} µs"
            + (f"; the loopback transfer (send → kernel receive stamp, floor) p50 {fmt(k['p50'])}, "
               f"p99 {fmt(k['p99'])} µs" if k else "")
            + f"; {line['commands_per_s']:.0f} COMMANDs/s = {fmt(line['bytes_per_s'])} B/s, "
              f"{pct(line['line_fraction'])} of {fmt(line['line_bytes_per_s'])} B/s"
            + ("" if line["one_command_per_datagram_fits"] else
               f" (one per datagram would be {fmt(line['one_command_per_datagram_bytes_per_s'])} B/s: "
               "more than the line carries, so one step per "
               f"{run['datagrams_per_step']} datagrams)")
            + ".")
    return lines + notes


def link_budget_tables(lb):
    line = lb["line_bytes_per_s"]
    hl = lb["hoverlink"]
    mav = {c["signed"]: c for c in lb["mavlink2"]["budgets"]}
    measured = lb.get("measured_flight")
    rates = lb["rates_hz"]
    lines = ["### Link budget",
             "",
             f"`scripts/bench-link-budget` at `{Path(lb['config']).name}`'s rates: COMMAND at "
             f"{rates['command']:.0f} Hz, TELEMETRY at {rates['telemetry']:.0f} Hz, "
             f"{lb['baud']:,.0f} baud 8N1 = {line:,.0f} B/s each way. Frame sizes encoded by the "
             "protocol library; MAVLink 2 at the same rates (full-length payloads, HEARTBEAT 1 Hz)"
             + ("; measured: serial counters of a real flight (daemon and shim)." if measured else "."),
             "",
             "| direction | hoverlink | B/s | of the line | MAVLink 2 | B/s | of the line | signed B/s | of the line | measured B/s |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    up, down = hl["flying"]
    rows = [
        ("uplink, flying", "COMMAND", up, "SET_ATTITUDE_TARGET + HEARTBEAT", "uplink_set_attitude_target",
         measured and measured["uplink_bytes_per_s"]),
        ("uplink, flying", "COMMAND", up, "MANUAL_CONTROL + HEARTBEAT", "uplink_manual_control", None),
        ("downlink, flying", "TELEMETRY + HELLO", down,
         "ATTITUDE + SERVO_OUTPUT_RAW + SYS_STATUS + HEARTBEAT", "downlink",
         measured and measured["downlink_bytes_per_s"]),
    ]
    for direction, what, ours, theirs, key, meas in rows:
        m0, m1 = mav[False][key], mav[True][key]
        lines.append(f"| {direction} | {what} | {fmt(ours['bytes_per_s'])} | {pct(ours['line_fraction'])} | "
                     f"{theirs} | {fmt(m0['bytes_per_s'])} | {pct(m0['line_fraction'])} | "
                     f"{fmt(m1['bytes_per_s'])} | {pct(m1['line_fraction'])} | {fmt(meas) if meas else ''} |")
    idle_up = hl["idle_in_session"][0]
    top = hl["telemetry_at_its_maximum"]
    start = hl["session_start_one_off"]
    lines += ["",
              f"Idle in session (no COMMAND due): HEARTBEAT {fmt(idle_up['bytes_per_s'])} B/s up "
              f"({pct(idle_up['line_fraction'])}). TELEMETRY at its {rates['telemetry_max']:.0f} Hz "
              f"maximum: {fmt(top['bytes_per_s'])} B/s down ({pct(top['line_fraction'])}). Session "
              f"start, once: {start['what']}: {fmt(start['uplink_bytes'])} B up "
              f"({1e3 * start['uplink_line_s']:.0f} ms of line), {fmt(start['downlink_bytes'])} B down.",
              "",
              "| frame | wire bytes | UART time (ms) | one way without air time (ms) |",
              "|---|---|---|---|"]
    for f in sorted(lb["wire_times"], key=lambda f: f["wire_bytes"]):
        lines.append(f"| {f['frame']} | {f['wire_bytes']} | {f['uart_ms']:.2f} | "
                     f"{f['one_way_ms_without_air']:.2f} |")
    lines += ["",
              "One way = UART into the XBee + its packetisation gap (RO = 3 character times, "
              f"{lb['wire_times'][0]['xbee_ro_gap_ms']:.2f} ms) + UART out; the radio's air time and "
              "acknowledgement (a few ms) come on top. Every hoverlink frame fits one RF packet "
              "(≤ 100 bytes).",
              "",
              "| MAVLink 2 message | role | wire bytes | signed | UART time (ms), signed |",
              "|---|---|---|---|---|"]
    for m in lb["mavlink2"]["messages"]:
        w, s = m["wire_bytes"], m["wire_bytes_signed"]
        wb = f"{w[0]}" if w[0] == w[1] else f"{w[0]}–{w[1]}"
        sb = f"{s[0]}" if s[0] == s[1] else f"{s[0]}–{s[1]}"
        lines.append(f"| {m['name']} | {m['role']} | {wb} | {sb} | {m['uart_ms']:.2f}, "
                     f"{m['uart_ms_signed']:.2f} |")
    return lines


def table(results):
    m = results["machine"]
    dates = [d["date"] for d in results["google_benchmark"].values() if d.get("date")]
    loads = [d["load_avg"][0] for d in results["google_benchmark"].values() if d.get("load_avg")]
    lines = [f"Measured by `scripts/bench` on {m['cpu']} ({m['cores']} cores), {m['os']}, "
             f"Linux {m['kernel']}, {m['compiler']}"
             + (f", {min(dates)[:10]}" if dates else "")
             + (f"; load average {fmt(min(loads))}–{fmt(max(loads))} while the programs ran "
                "(the machine is shared)" if loads else "")
             + ". Times per iteration: median of the repetitions, [min, max]. What each benchmark "
             "measures and how to read it: [docs/BENCHMARKS.md](docs/BENCHMARKS.md).", ""]
    lines += google_table(results)
    other = results["other"]
    if "latency" in other:
        lines += [""] + latency_table(other["latency"], m["cores"])
    if "link_budget" in other:
        lines += [""] + link_budget_tables(other["link_budget"])
    return "\n".join(lines)


def main():
    if len(sys.argv) != 4:
        sys.exit("usage: bench_report.py OUTDIR RESULTS_JSON README")
    directory, out_json, readme = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
    results = {"machine": machine(), "google_benchmark": {}, "other": {}}
    for path in sorted(directory.glob("*.json")):
        if path.name.startswith("bench_"):
            results["google_benchmark"][path.stem] = google_benchmark(path)
        else:
            results["other"][path.stem] = json.loads(path.read_text())
    out_json.write_text(json.dumps(results, indent=2) + "\n")
    text = readme.read_text()
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        readme.write_text(head + BEGIN + "\n" + table(results) + "\n" + END + tail)
    else:
        print(f"bench_report: no {BEGIN} marker in {readme}; table not written (add the markers "
              "where the table belongs)", file=sys.stderr)


if __name__ == "__main__":
    main()
