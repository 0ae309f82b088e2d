"""A sweep's ``report.md`` and plots: status counts, the result table (grouped means for Monte
Carlo), an optional "largest value of an axis that passes" table, and with ``plot=True`` a
heatmap for two grid axes, metric against the axis for one, distributions and failure counts
for Monte Carlo.

``[report]`` of the sweep file (all optional)::

    metric = "cart_max_err"          # the metric plotted (default: the first metric column)
    by = "control"                   # one heatmap / one line per value of this axis
    largest = {axis = "controller.omega_n", max = {max_err_j2 = 0.01}}
"""
from __future__ import annotations

import math
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from .spec import LIST_METRICS, SweepSpec


#: why a metric column can be nan in every ok row (said under the table instead of a bare "nan")
NAN_WHY = {"cart_max_err": "the base scenario's path is in joint space: there is no gripper target to "
                           "measure the Cartesian error against",
           "x_r_meas": "a joint without a [[disturbance]] step has no measured disturbance rejection"}


def nan_notes(cols: list[str], rows: list[dict[str, Any]]) -> list[str]:
    """One line per metric column that is nan in every ok row, saying why (:data:`NAN_WHY`)."""
    ok = [r for r in rows if r.get("status") == "ok"]
    out = []
    for c in cols:
        fam = c.rsplit("_j", 1)[0] if c not in NAN_WHY else c
        if ok and fam in NAN_WHY and all(isinstance(r[c], float) and math.isnan(r[c]) for r in ok):
            out.append(f"- `{c}` is nan: {NAN_WHY[fam]}.")
    return out


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def md_table(rows: list[list[Any]], head: list[str]) -> str:
    """A Markdown table."""
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(_fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(out)


def _scalar(spec: SweepSpec) -> list[str]:
    """The metric columns holding one float per row (list metrics such as ``err_trace`` stay in the table)."""
    return [c for c in spec.columns if c.rsplit("_j", 1)[0] not in LIST_METRICS]


def largest(spec: SweepSpec, rows: list[dict[str, Any]]) -> str:
    """Per combination of the other grid axes: the largest value of ``[report] largest.axis``
    whose run is ``ok`` and within every ``max`` bound, with its metrics."""
    cfg = spec.report.get("largest")
    if not cfg:
        return ""
    ax, bounds = cfg["axis"], dict(cfg.get("max", {}))
    others = [a.name for a in spec.axes if a.name != ax and a.kind != "dist"]
    best: dict[tuple, dict[str, Any] | None] = {}
    for r in rows:
        k = tuple(r[o] for o in others)
        best.setdefault(k, None)
        if r["status"] != "ok" or any(not (r[m] <= lim) for m, lim in bounds.items()):
            continue
        if best[k] is None or r[ax] > best[k][ax]:  # type: ignore[index]
            best[k] = r
    cols = [c for c in spec.columns]
    lines = [f"## Largest `{ax}` that runs ok" + (" with " + ", ".join(f"{m} <= {v:g}" for m, v in bounds.items())
                                                  if bounds else ""), ""]
    tab = [[*k, b[ax] if b else None, *[b[c] if b else None for c in cols]] for k, b in best.items()]
    lines.append(md_table(tab, [*others, ax, *cols]))
    return "\n".join(lines) + "\n"


def text(spec: SweepSpec, tab: pa.Table, stats: Any = None) -> str:
    """The Markdown report of a result table."""
    rows = tab.to_pylist()
    st = Counter(r["status"] for r in rows)
    ax = [a.name for a in spec.axes]
    cols = _scalar(spec)
    lines = [f"# Sweep `{spec.name}`", "", spec.description, "",
             f"Base scenario `{spec.base}`; {len(rows)} scenarios; status: "
             + ", ".join(f"{k} {v}" for k, v in sorted(st.items())) + ".", ""]
    if stats is not None and stats.computed:
        sim = getattr(stats, "simulated", stats.scenarios)
        lines += [f"This run: {stats.computed} chunks computed, {stats.skipped} resumed, {stats.scenarios} "
                  f"scenarios in {stats.wall_s:.1f} s, of which {sim} simulated ({sim / max(stats.wall_s, 1e-9):.1f} "
                  f"simulated scenarios/s; rows refused or in error are not counted; "
                  f"{stats.workers or 'no'} Dask workers).", ""]
    bad = [r for r in rows if r["status"] != "ok"]
    if any(a.kind == "dist" for a in spec.axes):
        grid = [a.name for a in spec.axes if a.kind != "dist"]
        groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
        for r in rows:
            groups[tuple(r[g] for g in grid)].append(r)
        tab_rows = []
        for k, rs in groups.items():
            ok = [r for r in rs if r["status"] == "ok"]
            stat = [f"{np.mean([r[c] for r in ok]):.4g} / {np.percentile([r[c] for r in ok], 95):.4g}"
                    if ok else "-" for c in cols]
            tab_rows.append([*k, len(rs), len(rs) - len(ok), *stat])
        lines += ["## Monte Carlo: mean / 95th percentile of the ok runs", "",
                  md_table(tab_rows, [*grid, "runs", "failed", *cols]), ""]
    else:
        lines += ["## Results", "", md_table([[r[a] for a in ax] + [r["status"]] + [r[c] for c in cols]
                                              for r in rows], [*ax, "status", *cols]), ""]
    notes = nan_notes(cols, rows)
    if notes:
        lines += notes + [""]
    big = largest(spec, rows)
    if big:
        lines += [big]
    if bad:
        lines += ["## Not ok", ""]
        lines += [f"- point {r['point']} ({', '.join(f'{a}={_fmt(r[a])}' for a in ax)}): {r['status']}: "
                  f"{r['reason']}" for r in bad[:50]]
        if len(bad) > 50:
            lines.append(f"- ... and {len(bad) - 50} more")
        lines.append("")
    return "\n".join(lines)


def axis_label(name: str) -> str:
    """An axis name with its unit from the scenario schema (``payload.mass [kg]``)."""
    from ..scenario.schema import key

    try:
        u = key(name).unit
    except KeyError:
        return name
    return f"{name} [{u}]" if u and u != "-" else name


def _metric_label(metric: str) -> str:
    from .spec import metric_unit

    try:
        return f"{metric} [{metric_unit(metric)}]"
    except (KeyError, ValueError, IndexError):
        return metric


def plots(spec: SweepSpec, tab: pa.Table, out: Path) -> list[Path]:
    """Heatmap (two grid axes), metric vs axis (one), or histogram + failure counts (Monte Carlo).

    Every panel of a figure shares one colour scale (labelled with the metric's unit); points
    that are not ``ok`` (refused by the design check, faulted, error) are marked and counted in
    every plot; a variant that ignores a heatmap axis (e.g. fixed gains and λ) is drawn across
    that axis, since its one run holds for every value of it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = tab.to_pylist()
    if not _scalar(spec):
        return []                                          # list metrics only (err_trace): nothing to draw
    metric = spec.report.get("metric", _scalar(spec)[0])
    by = spec.report.get("by")
    grid = [a for a in spec.axes if a.kind == "grid" and a.name != by]
    ax_by = next((a for a in spec.axes if a.name == by), None)
    if ax_by is not None and ax_by.kind != "dist":        # the file's order (the baseline first)
        vals_by = [v["name"] for v in ax_by.values] if ax_by.kind == "variant" else list(ax_by.values)
    else:
        vals_by = sorted({r[by] for r in rows}, key=str) if by else [None]
    mlabel = _metric_label(metric)
    files: list[Path] = []
    if any(a.kind == "dist" for a in spec.axes):
        fig, ax = plt.subplots(1, 2, figsize=(11, 4))
        for v in vals_by:
            x = [r[metric] for r in rows if r["status"] == "ok" and (by is None or r[by] == v)]
            ax[0].hist(x, bins=30, alpha=0.6, label=str(v) if by else None)
        ax[0].set_xlabel(mlabel)
        ax[0].set_ylabel("runs (ok)")
        if by:
            ax[0].legend(fontsize=8)
        cnt = Counter((str(r[by]) if by else "all", r["status"]) for r in rows)
        labels = sorted({k[0] for k in cnt})
        for i, s_ in enumerate(sorted({k[1] for k in cnt})):
            ax[1].bar(np.arange(len(labels)) + 0.2 * i, [cnt[(lab, s_)] for lab in labels], width=0.2, label=s_)
        ax[1].set_xticks(np.arange(len(labels)), labels, rotation=20, fontsize=8)
        ax[1].set_ylabel("runs by status")
        ax[1].legend(fontsize=8)
        files.append(out / "distribution.png")
    elif len(grid) >= 2:
        a0, a1 = grid[0].name, grid[1].name
        x0, x1 = grid[0].values, grid[1].values
        zs, bad, across = [], [], []
        for v in vals_by:
            z = np.full((len(x1), len(x0)), np.nan)
            nb = np.zeros((len(x1), len(x0)), bool)
            sel = [r for r in rows if (by is None or r[by] == v) and r[a0] in x0]
            spread = bool(sel) and all(r[a1] is None for r in sel)      # the variant ignores axis a1
            for r in sel:
                ii = range(len(x1)) if spread else ([x1.index(r[a1])] if r[a1] in x1 else [])
                j = x0.index(r[a0])
                for i in ii:
                    if r["status"] != "ok":
                        nb[i, j] = True
                    elif r[metric] is not None:
                        z[i, j] = r[metric] if np.isnan(z[i, j]) else max(z[i, j], r[metric])
            zs.append(z)
            bad.append(nb)
            across.append(spread)
        finite = np.concatenate([z[np.isfinite(z)] for z in zs]) if zs else np.zeros(0)
        vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        fig, axs = plt.subplots(1, len(vals_by), figsize=(4.5 * len(vals_by) + 1.0, 4.4), squeeze=False,
                                layout="constrained")
        im = None
        for ax, v, z, nb, spread in zip(axs[0], vals_by, zs, bad, across):
            im = ax.imshow(z, origin="lower", aspect="auto", vmin=vmin, vmax=vmax)
            for i, j in zip(*np.nonzero(nb)):
                ax.text(j, i, "x", ha="center", va="center", color="red", fontsize=10)
            ax.set_xticks(range(len(x0)), [_fmt(x) for x in x0], fontsize=8)
            ax.set_yticks(range(len(x1)), [_fmt(x) for x in x1], fontsize=8)
            ax.set_xlabel(axis_label(a0))
            ax.set_ylabel(axis_label(a1))
            note = f"\n({a1} does not apply: one run per column)" if spread else ""
            n_bad = int(nb.sum()) if not spread else int(nb.any(axis=0).sum())
            note += f"\nx = not ok ({n_bad})" if n_bad else ""
            ax.set_title(f"{metric}" + (f"\n{by} = {v}" if by else "") + note, fontsize=8)
        if im is not None:
            fig.colorbar(im, ax=list(axs[0]), label=mlabel)
        files.append(out / "heatmap.png")
    else:
        a0 = (grid[0] if grid else [a for a in spec.axes if a.kind == "grid"][0]).name
        fig, ax = plt.subplots(figsize=(7, 4))
        for v in vals_by:
            mine = [r for r in rows if (by is None or r[by] == v) and r[a0] is not None]
            pts = sorted((r[a0], r[metric]) for r in mine if r["status"] == "ok" and r[metric] is not None)
            nb = sorted(r[a0] for r in mine if r["status"] != "ok")
            lab = str(v) if by else "ok"
            if pts:
                line, = ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=lab)
                color = line.get_color()
            else:
                color = "gray"
            if nb:
                ax.plot(nb, [0.0] * len(nb), "x", color=color, markersize=9,
                        label=f"{lab}: not ok ({len(nb)}, see report.md)")
        ax.set_xlabel(axis_label(a0))
        ax.set_ylabel(mlabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        files.append(out / "metric_vs_axis.png")
    if len(files) and files[-1].name != "heatmap.png":
        fig.tight_layout()
    fig.savefig(files[-1], dpi=100)
    plt.close(fig)
    return files


def write(spec: SweepSpec, tab: pa.Table, out: Path, plot: bool = False, stats: Any = None) -> list[Path]:
    """Write ``out/report.md`` (and the plots with ``plot``); return the files written."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.md").write_text(text(spec, tab, stats), encoding="utf-8")
    files = [out / "report.md"]
    if plot:
        files += plots(spec, tab, out)
    return files
