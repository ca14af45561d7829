"""A run's report as people read it (a table on stdout) and as tools read it (JSON, PNG)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .figures import ms


def summary_table(report: dict) -> str:
    """The end-of-run table: one figure per line, units in the line."""
    bps = report["bytes_per_s_per_client"]
    rows = [
        ("rooms x trainees + observers",
         f"{report['rooms']} x {report['users_per_room']} + {report['observers_per_room']}"),
        ("measured window", f"{report['window_s']:.1f} s after {report['warmup_s']:g} s warm-up"),
        ("drag → reflecting frame p50 / p90 / p99 / max",
         " / ".join(ms(report[f"latency_{k}"]) for k in ("p50_s", "p90_s", "p99_s", "max_s"))
         + f"  ({report['latency_samples']} drags)"),
        ("drag → frame showing the node p50 / p99",
         f"{ms(report['visible_latency_p50_s'])} / {ms(report['visible_latency_p99_s'])}"),
        ("drags sent (unmatched)", f"{report['drags_sent']} ({report['drags_unmatched']})"),
        ("deltas received", f"{report['deltas_received']} ({report['deltas_per_s']:.0f}/s, "
                            f"{report['deltas_per_s_per_client']:.1f}/s per client)"),
        ("bytes/s per client mean (min..max)",
         f"{bps['mean'] / 1e3:.1f} kB/s ({bps['min'] / 1e3:.1f}..{bps['max'] / 1e3:.1f})"),
        ("  trainee / observer mean", f"{_kb(bps['trainee_mean'])} / {_kb(bps['observer_mean'])}"),
        ("grabs sent / granted / refused",
         f"{report['grabs_sent']} / {report['grabs_granted']} / {report['refused_grabs']}"),
        ("errors", f"{report['errors']} {report['errors_by_code'] or ''}".strip()),
        ("disconnects", f"{report['disconnects']} {report['disconnect_codes'] or ''}".strip()),
        ("physics rate (server, worst room)", _pct(report["physics_rate_ratio_min"])),
        ("client event-loop lag p99 / max",
         f"{ms(report['client_loop_lag_p99_s'])} / {ms(report['client_loop_lag_max_s'])}"),
    ]  # fmt: skip
    if report.get("observer_processes"):
        rows.append((f"observers' loop lag p99 ({report['observer_processes']} process)",
                     ms(report["observer_loop_lag_p99_s"])))  # fmt: skip
    for room in report["rooms_detail"]:
        server = room["server"]
        if server is None:
            rows.append((f"room {room['room']}", "server figures unavailable"))
            continue
        rows.append((
            f"room {room['room']} (server)",
            f"physics {_pct(server['physics_rate_ratio'])}, tick p50 {server['tick_ms_p50']:.2f} "
            f"p99 {server['tick_ms_p99']:.2f} ms, {server['active_nodes']} active nodes, "
            f"frames sent {server['frames_sent']} (we got {room['client']['frames_received']}), "
            f"node_locked {room['server_node_locked']} (we were refused {room['refused_grabs']})",
        ))  # fmt: skip
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k.ljust(width)}  {v}" for k, v in rows)


def _pct(value) -> str:
    return "n/a" if value is None else f"{value:.1%}"


def _kb(value) -> str:
    return "n/a" if value is None else f"{value / 1e3:.1f} kB/s"


def write_report(report: dict, out: str | Path, name: str = "loadtest") -> tuple[Path, Path]:
    """``out/{name}.json`` and ``out/{name}.png``; their paths."""
    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    json_path = path / f"{name}.json"
    json_path.write_text(json.dumps(report, indent=2) + "\n")
    png_path = path / f"{name}.png"
    latency_chart(report, png_path)
    return json_path, png_path


def latency_chart(report: dict, path: Path) -> None:
    """Latency over time (each drag a dot, the 99th percentile per second a line) and its
    distribution (log count) with p50/p90/p99 marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(report["timeline"]["t_s"])
    lat = np.asarray(report["timeline"]["latency_s"]) * 1e3
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.5), width_ratios=(2, 1))
    title = (f"{report['rooms']} room(s) x {report['users_per_room']} trainees + "
             f"{report['observers_per_room']} observers")  # fmt: skip
    if lat.size:
        left.plot(t, lat, ".", ms=2, alpha=0.4, color="tab:blue", label="drag → reflecting frame")
        seconds = np.floor(t).astype(int)
        keys = np.unique(seconds)
        p99 = [np.percentile(lat[seconds == k], 99) for k in keys]
        left.plot(keys + 0.5, p99, "-", color="tab:red", label="p99 per second")
        bins = np.linspace(0, max(lat.max(), 1.0), 60)
        right.hist(lat, bins=bins, color="tab:blue", alpha=0.8)
        right.set_yscale("log")
        for q, style in ((50, ":"), (90, "--"), (99, "-")):
            value = np.percentile(lat, q)
            right.axvline(value, color="k", ls=style, lw=1, label=f"p{q} {value:.1f} ms")
    left.axhline(50, color="grey", lw=0.8, ls="--", label="50 ms target")
    left.set(xlabel="time in the measured window, s", ylabel="latency, ms", title=title)
    left.legend(loc="upper right", fontsize=8)
    right.set(xlabel="latency, ms", ylabel="drags", title="distribution")
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
