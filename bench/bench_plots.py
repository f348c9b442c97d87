"""Hand-written SVG plots of a benchmark run (Python standard library only), used by bench/run.py.

    time_vs_vertices(rows, stages)  per-stage and total time against the vertex count, log-log,
                                    one dot per case (like the paper's Fig. 12)
    success_by_group(groups)        success-rate bars, by regime and by disk making
    scaling(points, fit, stages)    the scaling curve with its fitted log-log slope
"""

import math
from xml.sax.saxutils import escape

FONT = "font-family='DejaVu Sans, Arial, sans-serif'"
OK_COLOUR = "#2b6cb0"
FAIL_COLOUR = "#d62728"
STAGE_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#7f7f7f"]


def _num(v):
    return f"{v:.2f}".rstrip("0").rstrip(".")


def _svg(width, height, body, title):
    return (f"<svg xmlns='http://www.w3.org/2000/svg' width='{width}' height='{height}' "
            f"viewBox='0 0 {width} {height}' {FONT} font-size='11'>\n"
            f"<title>{escape(title)}</title>\n<rect width='100%' height='100%' fill='white'/>\n"
            + "".join(body) + "</svg>\n")


def _text(x, y, s, anchor="start", size=11, weight="normal", colour="#222", rotate=None, halo=False):
    transform = f" transform='rotate({rotate} {_num(x)} {_num(y)})'" if rotate is not None else ""
    # a white outline under the glyphs keeps a label readable over the lines it crosses
    outline = " stroke='white' stroke-width='3' paint-order='stroke'" if halo else ""
    return (f"<text x='{_num(x)}' y='{_num(y)}' text-anchor='{anchor}' font-size='{size}' "
            f"font-weight='{weight}' fill='{colour}'{outline}{transform}>{escape(str(s))}</text>\n")


def vertex_label(v):
    if v >= 1e6:
        return f"{v / 1e6:g}M"
    if v >= 1e3:
        return f"{v / 1e3:g}k"
    return f"{v:g}"


def seconds_label(s):
    if s >= 1:
        return f"{s:g} s"
    if s >= 1e-3:
        return f"{s * 1e3:g} ms"
    return f"{s * 1e6:g} µs"


def decade_range(values, pad_to=None):
    values = [v for v in values if v is not None and v > 0 and math.isfinite(v)]
    if pad_to:
        values += [v for v in pad_to if v > 0]
    if not values:
        return 1.0, 10.0
    lo, hi = min(values), max(values)
    lo_e, hi_e = math.floor(math.log10(lo)), math.ceil(math.log10(hi))
    if hi_e <= lo_e:
        hi_e = lo_e + 1
    return 10.0 ** lo_e, 10.0 ** hi_e


class LogAxes:
    """A log-log plotting area at (x, y) of size w x h for data in [xlo, xhi] x [ylo, yhi]."""

    def __init__(self, x, y, w, h, xrange, yrange):
        self.x, self.y, self.w, self.h = x, y, w, h
        self.lx = [math.log10(v) for v in xrange]
        self.ly = [math.log10(v) for v in yrange]

    def px(self, v):
        return self.x + self.w * (math.log10(v) - self.lx[0]) / (self.lx[1] - self.lx[0])

    def py(self, v):
        return self.y + self.h - self.h * (math.log10(v) - self.ly[0]) / (self.ly[1] - self.ly[0])

    def inside(self, xv, yv):
        return (xv > 0 and yv > 0 and self.lx[0] <= math.log10(xv) <= self.lx[1]
                and self.ly[0] <= math.log10(yv) <= self.ly[1])

    def frame(self, title=None, xlabel=None, ylabel=None, tick_labels=(True, True)):
        out = [f"<rect x='{_num(self.x)}' y='{_num(self.y)}' width='{_num(self.w)}' height='{_num(self.h)}' "
               "fill='none' stroke='#444'/>\n"]
        for e in range(round(self.lx[0]), round(self.lx[1]) + 1):
            X = self.px(10.0 ** e)
            out.append(f"<line x1='{_num(X)}' y1='{_num(self.y)}' x2='{_num(X)}' y2='{_num(self.y + self.h)}' "
                       "stroke='#ddd'/>\n")
            if tick_labels[0]:
                out.append(_text(X, self.y + self.h + 13, vertex_label(10.0 ** e), "middle", 10))
        step = 1 if self.ly[1] - self.ly[0] <= 8 else 2
        for e in range(round(self.ly[0]), round(self.ly[1]) + 1, step):
            Y = self.py(10.0 ** e)
            out.append(f"<line x1='{_num(self.x)}' y1='{_num(Y)}' x2='{_num(self.x + self.w)}' y2='{_num(Y)}' "
                       "stroke='#ddd'/>\n")
            if tick_labels[1]:
                out.append(_text(self.x - 4, Y + 3.5, seconds_label(10.0 ** e), "end", 10))
        if title:
            out.append(_text(self.x + self.w / 2, self.y - 6, title, "middle", 12, "bold"))
        if xlabel:
            out.append(_text(self.x + self.w / 2, self.y + self.h + 28, xlabel, "middle"))
        if ylabel:
            out.append(_text(self.x - 46, self.y + self.h / 2, ylabel, "middle", rotate=-90))
        return out

    def dot(self, xv, yv, colour, r=2.4, hollow=False, tip=None):
        if not self.inside(xv, yv):
            return ""
        fill = "none" if hollow else colour
        title = f"<title>{escape(tip)}</title>" if tip else ""
        return (f"<circle cx='{_num(self.px(xv))}' cy='{_num(self.py(yv))}' r='{r}' fill='{fill}' "
                f"fill-opacity='0.75' stroke='{colour}' stroke-width='1'>{title}</circle>\n")

    def polyline(self, points, colour, width=1.5, dash=None):
        pts = [(a, b) for a, b in points if self.inside(a, b)]
        if len(pts) < 2:
            return ""
        d = " ".join(f"{_num(self.px(a))},{_num(self.py(b))}" for a, b in pts)
        dash_attr = f" stroke-dasharray='{dash}'" if dash else ""
        return f"<polyline points='{d}' fill='none' stroke='{colour}' stroke-width='{width}'{dash_attr}/>\n"


def time_vs_vertices(rows, stages, title):
    """rows: dicts with vertices, success (bool), case_id, and t_<stage> / solver_seconds values
    (None when the stage did not run). One panel per stage plus the total, shared axes."""
    panels = [(f"t_{s}", s) for s in stages] + [("solver_seconds", "total (solve)")]
    cols = 4
    nrows = math.ceil(len(panels) / cols)
    pw, ph, left, top, gapx, gapy = 220, 170, 70, 58, 28, 62
    width = left + cols * pw + (cols - 1) * gapx + 20
    height = top + nrows * ph + (nrows - 1) * gapy + 60
    xrange = decade_range([r["vertices"] for r in rows])
    yrange = decade_range([r.get(k) for r in rows for k, _ in panels])
    body = [_text(width / 2, 22, title, "middle", 14, "bold"),
            _text(width / 2, 40, "each dot is one case; blue = certified, red ring = not certified; "
                  "stages repeated per remesh round are summed", "middle", 11, colour="#555")]
    for i, (key, label) in enumerate(panels):
        r, c = divmod(i, cols)
        ax = LogAxes(left + c * (pw + gapx), top + r * (ph + gapy), pw, ph, xrange, yrange)
        ran = [row for row in rows if row.get(key) and row[key] > 0]
        body += ax.frame(f"{label}  ({len(ran)}/{len(rows)} cases)", "vertices" if r == nrows - 1 else None,
                         "seconds" if c == 0 else None, (True, c == 0))
        for row in sorted(ran, key=lambda row: row["success"], reverse=True):
            ok = row["success"]
            body.append(ax.dot(row["vertices"], row[key], OK_COLOUR if ok else FAIL_COLOUR, hollow=not ok,
                               tip=f"{row['case_id']}: {row[key]:.4g} s"))
    return _svg(width, height, body, title)


def success_by_group(groups, title):
    """groups: [(group title, [(label, successes, total), ...]), ...] -> bar chart of rates."""
    bar, gap, group_gap, left, top, h = 46, 14, 40, 60, 60, 240
    n_bars = sum(len(items) for _, items in groups)
    width = left + n_bars * (bar + gap) + (len(groups) - 1) * group_gap + 30
    height = top + h + 90
    body = [_text(width / 2, 22, title, "middle", 14, "bold")]
    for pct in range(0, 101, 20):
        Y = top + h - h * pct / 100
        body.append(f"<line x1='{left}' y1='{_num(Y)}' x2='{width - 20}' y2='{_num(Y)}' stroke='#ddd'/>\n")
        body.append(_text(left - 6, Y + 4, f"{pct}%", "end", 10))
    body.append(_text(16, top + h / 2, "certified", "middle", rotate=-90))
    x = left + gap
    for name, items in groups:
        x0 = x
        for label, ok, total in items:
            rate = ok / total if total else 0
            Y = top + h - h * rate
            colour = OK_COLOUR if rate >= 0.998 else ("#e6a700" if rate >= 0.9 else FAIL_COLOUR)
            body.append(f"<rect x='{_num(x)}' y='{_num(Y)}' width='{bar}' height='{_num(top + h - Y)}' "
                        f"fill='{colour}'><title>{escape(label)}: {ok}/{total}</title></rect>\n")
            body.append(_text(x + bar / 2, Y - 14, f"{100 * rate:.1f}%", "middle", 10, "bold"))
            body.append(_text(x + bar / 2, Y - 3, f"{ok}/{total}", "middle", 9, colour="#555"))
            body.append(_text(x + bar / 2, top + h + 14, label, "middle", 10))
            x += bar + gap
        body.append(_text((x0 + x - gap) / 2, top + h + 34, name, "middle", 11, "bold"))
        x += group_gap
    body.append(f"<line x1='{left}' y1='{top + h}' x2='{width - 20}' y2='{top + h}' stroke='#444'/>\n")
    body.append(_text(width / 2, height - 14, "blue: at least 99.8% (the target), amber: at least 90%, red: below",
                      "middle", 10, colour="#555"))
    return _svg(width, height, body, title)


def scaling(points, fit, stage_points, title, target=None):
    """points: [(vertices, seconds, certified)], fit: (slope, intercept) of log10 t = a log10 n + b
    or None, stage_points: {stage: [(vertices, seconds)]}, target: (vertices, seconds) to mark, or None."""
    left, top, w, h = 80, 50, 520, 340
    width, height = left + w + 190, top + h + 60
    xs = [p[0] for p in points] or [1, 10]
    xrange = decade_range(xs, [target[0]] if target else None)
    ys = [p[1] for p in points] + [t for pts in stage_points.values() for _, t in pts]
    yrange = decade_range(ys, [target[1]] if target else None)
    ax = LogAxes(left, top, w, h, xrange, yrange)
    body = [_text(left + w / 2, 22, title, "middle", 14, "bold")]
    body += ax.frame(None, "vertices", "seconds")
    legend_y = top + 10
    for i, (stage, pts) in enumerate(stage_points.items()):
        colour = STAGE_COLOURS[i % len(STAGE_COLOURS)]
        pts = sorted(p for p in pts if p[1] and p[1] > 0)
        body.append(ax.polyline(pts, colour, 1.2, "4 3"))
        body.append(f"<line x1='{left + w + 16}' y1='{legend_y}' x2='{left + w + 36}' y2='{legend_y}' "
                    f"stroke='{colour}' stroke-dasharray='4 3' stroke-width='1.5'/>\n")
        body.append(_text(left + w + 42, legend_y + 4, stage, size=10))
        legend_y += 16
    pts = sorted(points)
    body.append(ax.polyline([(a, b) for a, b, _ in pts], "#222", 2))
    for a, b, ok in pts:
        body.append(ax.dot(a, b, OK_COLOUR if ok else FAIL_COLOUR, 4, not ok, f"{a} vertices: {b:.4g} s"))
    body.append(f"<line x1='{left + w + 16}' y1='{legend_y}' x2='{left + w + 36}' y2='{legend_y}' "
                "stroke='#222' stroke-width='2'/>\n")
    body.append(_text(left + w + 42, legend_y + 4, "total (solve)", size=10))
    legend_y += 16
    if fit:
        slope, intercept = fit
        # sampled, so that the part outside the plotting area is dropped point by point
        xs = [10 ** (ax.lx[0] + k * (ax.lx[1] - ax.lx[0]) / 200) for k in range(201)]
        line = [(x, 10 ** (intercept + slope * math.log10(x))) for x in xs]
        body.append(ax.polyline(line, FAIL_COLOUR, 1.2))
        body.append(f"<line x1='{left + w + 16}' y1='{legend_y}' x2='{left + w + 36}' y2='{legend_y}' "
                    f"stroke='{FAIL_COLOUR}' stroke-width='1.2'/>\n")
        body.append(_text(left + w + 42, legend_y + 4, f"fit: slope {slope:.3f}", size=10))
        legend_y += 16
        body.append(_text(left + 10, top + 18, f"log-log least-squares slope of total time: {slope:.3f}",
                          size=12, weight="bold"))
    else:
        body.append(_text(left + 10, top + 18, "too few finished levels for a slope", size=12))
    if target and ax.inside(*target):
        X, Y = ax.px(target[0]), ax.py(target[1])
        body.append(f"<path d='M {_num(X - 6)} {_num(Y)} L {_num(X)} {_num(Y - 6)} L {_num(X + 6)} {_num(Y)} "
                    f"L {_num(X)} {_num(Y + 6)} Z' fill='none' stroke='#2a7' stroke-width='2'>"
                    f"<title>target: {seconds_label(target[1])} at {vertex_label(target[0])} vertices</title></path>\n")
        body.append(_text(X + 9, Y + 4, f"target: {seconds_label(target[1])} at {vertex_label(target[0])}",
                          size=10, colour="#2a7", halo=True))
    body.append(_text(left + w + 16, legend_y + 14, "hollow red: not certified", size=9, colour="#555"))
    return _svg(width, height, body, title)
