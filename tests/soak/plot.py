"""The soak's resources over time as an SVG: each process's RSS (top) and open
descriptors (bottom) at every sample, chaos events as grey lines. No plotting library:
a few polylines (the soak must run where only Python's standard library is)."""

import json

COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf", "#000000"]
W, H, PAD = 900, 260, 50


def panel(rows, names, key, y0, title, events, t_max):
    vals = [r["procs"][n][key] for r in rows for n in names if n in r["procs"]]
    lo, hi = (min(vals), max(vals)) if vals else (0, 1)
    hi = hi if hi > lo else lo + 1
    x = lambda t: PAD + (W - 2 * PAD) * t / max(t_max, 1)  # noqa: E731
    y = lambda v: y0 + H - PAD - (H - 2 * PAD) * (v - lo) / (hi - lo)  # noqa: E731
    out = ['<text x="%d" y="%d" font-size="13">%s (%g to %g)</text>' % (PAD, y0 + 20, title, lo, hi)]
    for t, label in events:
        out.append('<line x1="%.1f" y1="%d" x2="%.1f" y2="%d" stroke="#ddd"><title>%s</title></line>'
                   % (x(t), y0 + PAD, x(t), y0 + H - PAD, label))
    for i, n in enumerate(names):
        pts = " ".join("%.1f,%.1f" % (x(r["t_s"]), y(r["procs"][n][key])) for r in rows if n in r["procs"])
        if pts:
            out.append('<polyline fill="none" stroke="%s" points="%s"><title>%s</title></polyline>'
                       % (COLOURS[i % len(COLOURS)], pts, n))
    return out


def write_svg(samples_path, events, t_start, out_path):
    rows = [json.loads(l) for l in open(samples_path)]
    if not rows:
        return
    names = sorted({n for r in rows for n in r["procs"]})
    t_max = rows[-1]["t_s"]
    ev = [(e["t0"] - t_start, "%s %s" % (e["action"], e["target"])) for e in events]
    body = panel(rows, names, "rss_kib", 0, "RSS, KiB", ev, t_max)
    body += panel(rows, names, "fds", H, "open descriptors", ev, t_max)
    legend = ['<text x="%d" y="%d" font-size="12" fill="%s">%s</text>'
              % (PAD + 110 * (i % 7), 2 * H + 15 + 16 * (i // 7), COLOURS[i % len(COLOURS)], n)
              for i, n in enumerate(names)]
    svg = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif">'
           % (W, 2 * H + 50)] + body + legend + [
        '<text x="%d" y="%d" font-size="12">wall seconds; grey: chaos events</text>' % (W - 260, 2 * H - 10),
        "</svg>"]
    with open(out_path, "w") as f:
        f.write("\n".join(svg))
