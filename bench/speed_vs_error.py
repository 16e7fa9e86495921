#!/usr/bin/env python3
"""Speed against error report (issue 17): turns the rows of sv_speed_vs_error and the cases of
sv_transfer_stability into speed_vs_error.json, speed_vs_error.md (the tables) and
speed_vs_error.svg (ms per request, log, against PSNR and against point-transfer error, one
marker per method and setting, the Pareto front drawn), with matplotlib. bench/speed_vs_error.sh
runs it; --check validates a report directory (the ctest), --self-test shows that the check
catches broken reports.

  speed_vs_error.py --rows rows.json --stability stability.json --out DIR [--elapsed S]
                    [--skipped TEXT]...
  speed_vs_error.py --redraw speed_vs_error.json --out DIR
  speed_vs_error.py --check DIR
  speed_vs_error.py --self-test DIR
"""
import argparse
import copy
import json
import math
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET

REQUIRED = ("scene", "method", "config", "ms_p50", "ms_p90", "error_px_median", "error_px_p90")
PEERS = ("opencv", "homography", "epipolar", "oracle")
NAMES = ("speed_vs_error.json", "speed_vs_error.md", "speed_vs_error.svg")


def is_bound(row):
    """The oracle needs the true cameras: a bound to compare with, not a setting to choose."""
    return "oracle" in row["method"]


def pareto(rows, key_y, better_high):
    """Flags of the rows no other row beats in both time (lower) and key_y (bounds left out)."""
    flags = []
    for r in rows:
        y = r[key_y]
        dominated = is_bound(r)
        for o in rows:
            if dominated:
                break
            if o is r or is_bound(o):
                continue
            oy = o[key_y]
            no_worse = o["ms_p50"] <= r["ms_p50"] and (oy >= y if better_high else oy <= y)
            better = o["ms_p50"] < r["ms_p50"] or (oy > y if better_high else oy < y)
            dominated = no_worse and better
        flags.append(not dominated)
    return flags


# The recommendation, per scene, among sparseview's own render rows: for still frames, where time
# hardly matters, the best PSNR (of the rows within STILL_DB of it, the best SSIM: PSNR does not
# see aliasing); for interactive use the fastest row within INTERACTIVE_DB of that best PSNR.
STILL_DB = 0.1
INTERACTIVE_DB = 0.5


def recommend(rows):
    mine = [r for r in rows if r["method"].startswith("render ") and "psnr_db" in r]
    if not mine:
        return {}
    best = max(r["psnr_db"] for r in mine)
    near = lambda db: [r for r in mine if r["psnr_db"] >= best - db]
    still = max(near(STILL_DB), key=lambda r: (r.get("ssim", 0), -r["ms_p50"]))
    interactive = min(near(INTERACTIVE_DB), key=lambda r: r["ms_p50"])
    pick = lambda r: {"method": r["method"], "config": r["config"], "ms_p50": r["ms_p50"],
                      "psnr_db": r["psnr_db"], "ssim": r.get("ssim")}
    return {"still": pick(still), "interactive": pick(interactive)}


def legend_key(row):
    """Method and setting without the scene-specific parts (view numbers, fitted residuals)."""
    config = re.sub(r" \(view \d+(, seed RMS [0-9.]+ px)?\)", "", row["config"])
    config = re.sub(r"best of \d+ sources", "best source", config)
    config = config.replace(", scene as loaded", "").replace(", held-out points only", "")
    config = re.sub(r"(synthetic|vgg|measured) cameras", "true cameras", config)
    return row["method"] + ": " + config


def recommend_across(report):
    """Over the scenes, among the render settings every scene has: for still frames the best mean
    PSNR (of those within STILL_DB of it, the best mean SSIM); for interactive use the fastest
    (mean ms) that is within INTERACTIVE_DB of each scene's best render on every scene."""
    by_name = {sc["scene"]: sc for sc in report["scenes"]}
    groups, best = {}, {}
    for r in report["rows"]:
        if r["method"].startswith("render ") and "psnr_db" in r:
            groups.setdefault(summary_key(r, by_name[r["scene"]]), []).append(r)
            best[r["scene"]] = max(best.get(r["scene"], -1e9), r["psnr_db"])
    n = len(report["scenes"])
    means = []
    for k, rs in groups.items():
        if len(rs) != n:
            continue
        method = rs[0]["method"]
        means.append({"method": method, "config": k[len(method) + 2:],
                      "ms_p50": sum(r["ms_p50"] for r in rs) / n,
                      "psnr_db": sum(r["psnr_db"] for r in rs) / n,
                      "ssim": sum(r.get("ssim", 0) for r in rs) / n,
                      "worst_loss_db": max(best[r["scene"]] - r["psnr_db"] for r in rs)})
    if not means:
        return {}
    top = max(m["psnr_db"] for m in means)
    still = max((m for m in means if m["psnr_db"] >= top - STILL_DB), key=lambda m: m["ssim"])
    fast = [m for m in means if m["worst_loss_db"] <= INTERACTIVE_DB] or [still]
    return {"still": still, "interactive": min(fast, key=lambda m: m["ms_p50"])}


def summary_key(row, scene):
    """legend_key with the scene's own number of sources said as "all sources"."""
    n = len(scene["sources"])
    return re.sub(r"\b%d sources\b" % n, "all sources", legend_key(row))


def summary(report):
    """One line per method and setting, one column per scene: ms p50, PSNR, point error."""
    scenes = report["scenes"]
    keys, cells = [], {}
    for sc in scenes:
        for r in report["rows"]:
            if r["scene"] != sc["scene"]:
                continue
            k = summary_key(r, sc)
            if k not in keys:
                keys.append(k)
            cell = "%s ms" % fmt(r["ms_p50"], 1)
            if "psnr_db" in r:
                cell += ", %s dB" % fmt(r["psnr_db"])
            cell += ", %s px" % fmt(r["error_px_median"])
            cells[(k, sc["scene"])] = cell
    out = ["| method: setting | " + " | ".join(sc["scene"] for sc in scenes) + " |",
           "| --- | " + " | ".join(["---"] * len(scenes)) + " |"]
    for k in keys:
        out.append("| %s | %s |" % (k, " | ".join(cells.get((k, sc["scene"]), "")
                                                    for sc in scenes)))
    return out


def fmt(v, digits=2):
    if v is None:
        return "-"
    if isinstance(v, float):
        if v != 0 and abs(v) < 10 ** -digits:
            return "%.1e" % v
        return "%.*f" % (digits, v)
    return str(v)


def build(args):
    with open(args.rows) as f:
        raw = json.load(f)
    if raw.get("format") == "sparseview-speed-vs-error":  # --redraw: a report's own figures
        report = raw
    else:
        with open(args.stability) as f:
            stability = json.load(f)
        report = {
            "format": "sparseview-speed-vs-error",
            "version": 1,
            "machine": {"gl": raw["gl"], "hardware_threads": raw["hardware_threads"]},
            "runs": raw["runs"],
            "quick": raw["quick"],
            "interactive": raw["interactive"],
            "elapsed_s": args.elapsed,
            "load_average": args.load,
            "skipped": args.skipped,
            "scenes": raw["scenes"],
            "rows": raw["rows"],
            "stability": stability["cases"],
        }
    rows = report["rows"]
    for sc in report["scenes"]:
        mine = [r for r in rows if r["scene"] == sc["scene"]]
        imaged = [r for r in mine if "psnr_db" in r]
        for r, flag in zip(imaged, pareto(imaged, "psnr_db", True)):
            r["pareto_psnr"] = flag
        for r, flag in zip(mine, pareto(mine, "error_px_median", False)):
            r["pareto_error"] = flag
        sc["recommended"] = recommend(mine)
    report["recommended"] = recommend_across(report)
    os.makedirs(args.out, exist_ok=True)
    write_atomic(os.path.join(args.out, NAMES[0]), json.dumps(report, indent=1) + "\n")
    write_atomic(os.path.join(args.out, NAMES[1]), markdown(report))
    plot(report, os.path.join(args.out, NAMES[2]))
    print("speed_vs_error: wrote %s" % ", ".join(os.path.join(args.out, n) for n in NAMES))


def write_atomic(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def markdown(report):
    gl = report["machine"]["gl"]
    out = []
    out.append("# Speed against error\n")
    out.append(" ".join([
        "`bash bench/speed_vs_error.sh`%s: %s (%s), %d hardware threads, %d timed requests per row"
        " after one warm-up%s." % (
            " --quick" if report["quick"] else "", gl["renderer"], gl["platform"],
            report["machine"]["hardware_threads"], report["runs"],
            (", %.0f s in all" % report["elapsed_s"] if report["elapsed_s"] else "") +
            (", load average %s" % report["load_average"] if report.get("load_average") else "")),
        "ms = wall time per request in one process (seeds document to pixels read back, no",
        "encoding), p50 / p90; CPU ms = the process's CPU time per request (all threads,",
        "llvmpipe's included), which load from other processes inflates less.",
        "PSNR, coverage: `sparseview eval`'s leave-one-out measure (view rendered from the others,",
        "seeded by half of the points it shares with them, scored over their hull, nothing",
        "masked), every row of a scene at one size: the smallest of the photograph's and the",
        "outputs' (images resampled to it).",
        "Point error: the held-out shared points against their exact projection (synthetic) or",
        "their measured position (Merton).",
        "%s = the interactive request mode (no MSAA, bilinear lookups)." % report["interactive"],
        "Recommended: of sparseview's render rows, for still frames the best PSNR (of those within",
        "%.1f dB of it the best SSIM), for interactive use the fastest within %.1f dB of that best"
        % (STILL_DB, INTERACTIVE_DB),
        "(across the scenes: mean PSNR, and within that of the best render on every scene).",
        "**P** = on the Pareto front (no row both faster and better; the oracle, which needs the",
        "true cameras, is a bound and left out of it).\n"]))
    for s in report["skipped"]:
        out.append("- skipped: %s\n" % s)
    out.append("\n## Summary: ms per request (p50), PSNR, median point-transfer error\n")
    for use, r in sorted(report.get("recommended", {}).items()):
        out.append("- recommended for %s (means over the %d scenes): %s, %s (%.1f ms, %.2f dB, "
                   "SSIM %.3f; at most %.2f dB below the best render of any scene)" %
                   (use, len(report["scenes"]), r["method"], r["config"], r["ms_p50"],
                    r["psnr_db"], r["ssim"], r["worst_loss_db"]))
    out.append("")
    out.extend(summary(report))
    for sc in report["scenes"]:
        out.append("\n## %s: view %d from %s, %d seeds, %d held-out points, %dx%d (%s truth), "
                   "scored at %s\n" %
                   (sc["scene"], sc["view"], sc["sources"], sc["seeds"], sc["held_out_points"],
                    sc["width"], sc["height"], sc["truth"], sc.get("score_size", "?")))
        for use, r in sorted(sc.get("recommended", {}).items()):
            out.append("- recommended for %s: %s, %s (%.1f ms, %.2f dB, SSIM %.3f)" %
                       (use, r["method"], r["config"], r["ms_p50"], r["psnr_db"], r["ssim"]))
        out.append("")
        out.append("| method | setting | ms p50 | ms p90 | CPU ms p50 | PSNR dB | coverage | "
                   "error px median | error px p90 | placed |")
        out.append("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        for r in [r for r in report["rows"] if r["scene"] == sc["scene"]]:
            psnr = fmt(r.get("psnr_db"))
            if r.get("pareto_psnr"):
                psnr = "**%s** P" % psnr
            err = fmt(r["error_px_median"], 3)
            if r.get("pareto_error"):
                err = "**%s** P" % err
            cov = "%.1f%%" % (100 * r["coverage"]) if "coverage" in r else "-"
            out.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %d/%d |" %
                       (r["method"], r["config"], fmt(r["ms_p50"]), fmt(r["ms_p90"]),
                        fmt(r.get("cpu_ms_p50")), psnr, cov,
                        err, fmt(r["error_px_p90"], 3), r["points_placed"], r["points_scored"]))
    out.append("\n## Numerical stability: the hard cases of tests/transfer\n")
    out.append("Median (max) error in px of the scored points against their exact projection; "
               "`-` with a count: the method places none of them.\n")
    methods = ["all-seeds", "paper basis", "epipolar intersection", "oracle (true cameras)"]
    for c in report["stability"]:
        for m in sorted(c["methods"]):
            if m not in methods:
                methods.append(m)
    out.append("| case | noise px | " + " | ".join(methods) + " | what the code does |")
    out.append("| --- | ---: | " + " | ".join(["---:"] * len(methods)) + " | --- |")
    for c in report["stability"]:
        cells = []
        for m in methods:
            v = c["methods"].get(m)
            if v is None:
                cells.append("")
            elif "refused" in v:
                cells.append("refused")
            elif v["placed"] == 0:
                cells.append("- (0/%d placed)" % v["scored"])
            else:
                cell = "%s (%s)" % (fmt(v["median_px"], 3), fmt(v["max_px"], 3))
                if v["placed"] < v["scored"]:
                    cell += " %d/%d placed" % (v["placed"], v["scored"])
                cells.append(cell)
        out.append("| %s | %s | %s | %s |" % (c["case"], fmt(c["noise_px"], 1), " | ".join(cells),
                                              c["behaviour"].replace("|", "\\|")))
    return "\n".join(out) + "\n"


def plot(report, path):
    import matplotlib
    matplotlib.use("Agg")
    matplotlib.rcParams["svg.fonttype"] = "none"  # Text as text: a smaller, searchable SVG.
    matplotlib.rcParams["svg.hashsalt"] = "sparseview"  # Stable ids: reruns diff cleanly.
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    scenes = report["scenes"]
    by_name = {sc["scene"]: sc for sc in scenes}
    key = lambda r: summary_key(r, by_name[r["scene"]])
    keys, methods, settings = [], [], []
    for r in report["rows"]:
        k = key(r)
        if k not in keys:
            keys.append(k)
        if r["method"] not in methods:
            methods.append(r["method"])
        setting = k[len(r["method"]) + 2:]
        if setting not in settings:
            settings.append(setting)
    # Colour = method, marker = setting: one marker per method and setting.
    markers = "os^vD<>pPX*hd8H"
    colours = list(plt.get_cmap("tab10").colors) + ["black", "gold", "cyan", "navy", "lime"]
    style = {}
    for r in report["rows"]:
        k = key(r)
        style[k] = (markers[settings.index(k[len(r["method"]) + 2:]) % len(markers)],
                    colours[methods.index(r["method"]) % len(colours)])
    fig, axes = plt.subplots(len(scenes), 2, figsize=(13, 3.6 * len(scenes) + 0.4 * len(keys) / 2),
                             squeeze=False)
    for row_axes, sc in zip(axes, scenes):
        rows = [r for r in report["rows"] if r["scene"] == sc["scene"]]
        for ax, ykey, flag, label in ((row_axes[0], "psnr_db", "pareto_psnr", "PSNR dB (unmasked)"),
                                      (row_axes[1], "error_px_median", "pareto_error",
                                       "point-transfer error px (median)")):
            pts = [r for r in rows if ykey in r]
            for r in pts:
                m, c = style[key(r)]
                y = r[ykey]
                if ykey == "error_px_median":
                    y = max(y, 1e-3)  # exact transfers on a log axis
                ax.errorbar(r["ms_p50"], y, xerr=[[0], [max(0.0, r["ms_p90"] - r["ms_p50"])]],
                            fmt=m, color=c, markersize=7, markeredgecolor="black",
                            markeredgewidth=0.5, elinewidth=0.8, capsize=2)
            front = sorted([r for r in pts if r.get(flag)], key=lambda r: r["ms_p50"])
            if front:
                fy = [max(r[ykey], 1e-3) if ykey == "error_px_median" else r[ykey] for r in front]
                ax.step([r["ms_p50"] for r in front], fy, where="post", color="black",
                        linewidth=1.0, linestyle="--", zorder=0)
            ax.set_xscale("log")
            if ykey == "error_px_median":
                ax.set_yscale("log")
            ax.set_xlabel("ms per request (p50; bar to p90), log")
            ax.set_ylabel(label if ykey == "psnr_db" else label + "; < 1e-3 drawn at 1e-3")
            ax.grid(True, which="major", alpha=0.3)
            ax.set_title("%s: view %d from %s" % (sc["scene"], sc["view"], sc["sources"]),
                         fontsize=10)
    handles = [Line2D([], [], linestyle="", marker=style[k][0], color=style[k][1],
                      markeredgecolor="black", markeredgewidth=0.5, label=k) for k in keys]
    handles.append(Line2D([], [], color="black", linestyle="--", label="Pareto front"))
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=7.5, frameon=False)
    legend_in = 0.17 * (len(handles) + 1) / 2 + 0.3
    fig.tight_layout(rect=(0, legend_in / fig.get_figheight(), 1, 1))
    fig.savefig(path + ".tmp.svg", format="svg")
    os.replace(path + ".tmp.svg", path)
    plt.close(fig)


def check(directory):
    """Problems of a report directory (empty = good)."""
    problems = []
    for n in NAMES:
        p = os.path.join(directory, n)
        if not os.path.isfile(p) or os.path.getsize(p) == 0:
            problems.append("%s is missing or empty" % p)
    if problems:
        return problems
    with open(os.path.join(directory, NAMES[0])) as f:
        report = json.load(f)
    rows = report.get("rows", [])
    if not rows:
        problems.append("no rows")
    for i, r in enumerate(rows):
        for k in REQUIRED:
            if k not in r:
                problems.append("row %d (%s, %s) has no %s" % (i, r.get("method"), r.get("config"),
                                                               k))
            elif k.startswith(("ms_", "error_")) and not (isinstance(r[k], (int, float)) and
                                                          math.isfinite(r[k]) and r[k] >= 0):
                problems.append("row %d (%s): %s = %r" % (i, r.get("method"), k, r[k]))
        if "psnr_db" in r and "coverage" not in r:
            problems.append("row %d (%s): PSNR without coverage" % (i, r.get("method")))
    for peer in PEERS:
        if not any(peer in r.get("method", "") for r in rows):
            problems.append("no row whose method contains '%s'" % peer)
    if not report.get("stability"):
        problems.append("no numerical-stability cases")
    with open(os.path.join(directory, NAMES[1])) as f:
        md = f.read()
    table_rows, header = 0, ""
    for line in md.splitlines():  # Rows of the per-scene and stability tables (not the summary).
        if not line.startswith("|"):
            header = ""
        elif not header:
            header = line
        elif not line.startswith("| ---") and header.startswith(("| method | setting", "| case")):
            table_rows += 1
    expected = len(rows) + len(report.get("stability", []))
    if table_rows != expected:
        problems.append("the markdown has %d table rows, the JSON %d" % (table_rows, expected))
    try:
        svg = ET.parse(os.path.join(directory, NAMES[2])).getroot()
        if not svg.tag.endswith("svg"):
            problems.append("speed_vs_error.svg is not an SVG document")
    except ET.ParseError as e:
        problems.append("speed_vs_error.svg does not parse: %s" % e)
    return problems


def self_test(directory):
    """The check must reject each kind of broken report."""
    with open(os.path.join(directory, NAMES[0])) as f:
        good = json.load(f)
    with open(os.path.join(directory, NAMES[1])) as f:
        md = f.read()
    with open(os.path.join(directory, NAMES[2])) as f:
        svg = f.read()
    breakages = {
        "row without a time": lambda j: j["rows"][0].pop("ms_p50"),
        "row without an error": lambda j: j["rows"][-1].pop("error_px_median"),
        "non-finite time": lambda j: j["rows"][1].__setitem__("ms_p90", float("nan")),
        "no opencv peer": lambda j: j.__setitem__(
            "rows", [r for r in j["rows"] if "opencv" not in r["method"]]),
        "no oracle": lambda j: j.__setitem__(
            "rows", [r for r in j["rows"] if "oracle" not in r["method"]]),
    }
    failures = []
    if check(directory):
        failures.append("the good report fails the check: %s" % check(directory))
    for name, breakage in list(breakages.items()) + [("truncated svg", None)]:
        with tempfile.TemporaryDirectory() as tmp:
            j = copy.deepcopy(good)
            if breakage:
                breakage(j)
            with open(os.path.join(tmp, NAMES[0]), "w") as f:
                json.dump(j, f, allow_nan=True)
            with open(os.path.join(tmp, NAMES[1]), "w") as f:
                f.write(md)
            with open(os.path.join(tmp, NAMES[2]), "w") as f:
                f.write(svg if breakage else svg[: len(svg) // 2])
            if not check(tmp):
                failures.append("the check accepts a report with: %s" % name)
    return failures


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rows")
    p.add_argument("--stability")
    p.add_argument("--out")
    p.add_argument("--elapsed", type=float, default=0.0)
    p.add_argument("--skipped", action="append", default=[])
    p.add_argument("--load", default="", help="1-minute load average at the start and the end")
    p.add_argument("--redraw", metavar="REPORT",
                   help="a speed_vs_error.json: its tables and plot again, nothing measured")
    p.add_argument("--check", metavar="DIR")
    p.add_argument("--self-test", metavar="DIR")
    args = p.parse_args()
    if args.check or args.self_test:
        problems = check(args.check) if args.check else self_test(args.self_test)
        for pr in problems:
            print("speed_vs_error: %s" % pr, file=sys.stderr)
        if not problems:
            print("speed_vs_error: %s" % ("report complete" if args.check else
                                          "the check rejects every broken report"))
        return 1 if problems else 0
    if args.redraw:
        args.rows = args.redraw
    if not (args.rows and args.out and (args.stability or args.redraw)):
        p.error("--rows, --stability and --out are required (or --redraw REPORT --out DIR, "
                "--check DIR, --self-test DIR)")
    build(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
