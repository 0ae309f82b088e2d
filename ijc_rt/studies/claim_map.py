"""The thesis claim map (issue 20): every chapter-5 claim re-judged over a forgetting factor λ ×
initial covariance σ grid, from the shipped sweep ``thesis_claim_map`` (``ijc-rt sweep
thesis_claim_map``; its metric ``err_trace`` is every run's joint-side error).

The verdicts come from the same claim functions as the report (:mod:`.thesis_claims`), fed
by :class:`SweepRuns` instead of :class:`~.thesis_claims.Runs`: at the files' own point
(λ 0.98, σ 100) the sweep's traces equal the report's runs sample for sample (tested).
Fig. 5.10's runs A/B start from a vector learned by an earlier run (two runs in sequence),
which a sweep point does not hold: those two claims are not mapped.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np

from .tables import md_table
from .thesis_claims import CLAIMS, Claim
from .thesis_runs import Errors

SPEC = "thesis_claim_map"
#: claims a sweep point cannot judge, with the reason
NOT_MAPPED = {"5.4.1-runsAB": "starts from the vector an earlier run learned (two runs in sequence)",
              "5.4.1-runsAB-crude": "Fig. 5.10's runs are not part of the grid"}
#: verdict codes of the map: 1 confirmed, 0 not confirmed, -1 no verdict
CODE = {True: 1, False: 0, None: -1}


class SweepRuns:
    """The runs of one (λ, σ) point of the claim-map sweep, as :class:`~.thesis_claims.Runs` gives them."""

    def __init__(self, rows: list[dict[str, Any]], lam: float, sigma: str, T: float = 0.01) -> None:
        self._e: dict[tuple[str, str], np.ndarray] = {}
        for r in rows:
            fixed = r["controller.adaptive.lam"] is None
            if r["status"] != "ok" or not (fixed or (r["controller.adaptive.lam"] == lam and r["sigma"] == sigma)):
                continue
            exp, variant = r["run"].split()
            self._e[(exp, variant)] = np.array([r[f"err_trace_j{j}"] for j in (1, 2, 3)], float).T
        self.T = T

    def errors(self, exp: str, variant: str) -> Errors:
        """Joint-side errors of ``exp`` / ``variant`` at this point (KeyError when it did not run ok)."""
        e = self._e[(exp, variant)]
        return Errors(np.arange(e.shape[0]) * self.T, e, self.T)


def load(out: str | Path, run: bool = True) -> tuple[list[dict[str, Any]], list[float], list[str]]:
    """Run (or resume) the sweep into ``out`` (synchronously, one process) and read it back:
    rows, the λ values and the σ names of the grid."""
    from ..sweep import load_results, load_spec, run_sweep

    spec = load_spec(SPEC)
    if run:
        run_sweep(spec, out, workers=1, progress=False)
    rows = load_results(out).to_pylist()
    axes = {a.name: a for a in spec.axes}
    return rows, [float(x) for x in axes["controller.adaptive.lam"].values], [v["name"] for v in axes["sigma"].values]


def claim_map(rows: list[dict[str, Any]], lams: list[float], sigmas: list[str],
              claims: tuple[Callable[..., Claim], ...] = CLAIMS) -> dict[str, dict[str, Any]]:
    """Per mapped claim: ``codes`` (len(λ), len(σ)) verdict codes (:data:`CODE`), the claim text
    and, per point, the verdict reason."""
    out: dict[str, dict[str, Any]] = {}
    for i, lam in enumerate(lams):
        for j, sg in enumerate(sigmas):
            src = SweepRuns(rows, lam, sg)
            for f in claims:
                probe = f.__name__
                try:
                    c = f(src)
                except KeyError:           # a run of this claim is not in the sweep (runs A/B) or failed
                    continue
                if c.key in NOT_MAPPED:
                    continue
                d = out.setdefault(c.key, {"claim": c.claim, "source": c.source, "fn": probe,
                                           "codes": np.full((len(lams), len(sigmas)), -2, int)})
                d["codes"][i, j] = CODE[c.ok]
    return out


def region(codes: np.ndarray, lams: list[float], sigmas: list[str]) -> str:
    """One sentence: where (λ, σ) the claim is confirmed, row by row of λ."""
    n, tot = int((codes == 1).sum()), codes.size
    if n == 0:
        return f"confirmed nowhere on the grid ({tot} points; no verdict at {int((codes == -1).sum())})"
    if n == tot:
        return f"confirmed at every point of the grid ({tot})"
    parts = []
    for i, lam in enumerate(lams):
        s = [sigmas[j] for j in range(len(sigmas)) if codes[i, j] == 1]
        if s:
            parts.append(f"λ {lam:g}: σ {', '.join(s)}" if len(s) < len(sigmas) else f"λ {lam:g}: every σ")
    return f"confirmed at {n} of {tot} points: " + "; ".join(parts) + \
        (f" (no verdict at {int((codes == -1).sum())})" if (codes == -1).any() else "")


def heatmaps(cm: dict[str, dict[str, Any]], lams: list[float], sigmas: list[str], outdir: str | Path) -> list[Path]:
    """One PNG per claim (``claim_map_<key>.png``): confirmed / not confirmed / no verdict over λ × σ."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    cols = {1: "#3a9a4a", 0: "#c8423b", -1: "#9a9a9a"}
    cmap = ListedColormap([cols[-1], cols[0], cols[1]])
    files = []
    for key, d in cm.items():
        fig, ax = plt.subplots(figsize=(6.2, 4.2))
        ax.imshow(d["codes"], origin="lower", aspect="auto", cmap=cmap, vmin=-1, vmax=1)
        ax.set_xticks(range(len(sigmas)), [f"{s}" for s in sigmas])
        ax.set_yticks(range(len(lams)), [f"{x:g}" for x in lams])
        ax.set_xlabel("σ (F(0) = σ I)")
        ax.set_ylabel("λ (forgetting factor)")
        i0, j0 = lams.index(0.98) if 0.98 in lams else None, sigmas.index("100") if "100" in sigmas else None
        if i0 is not None and j0 is not None:
            ax.plot(j0, i0, marker="*", color="white", markersize=14, markeredgecolor="black")
        ax.set_title(f"{key}: {d['claim']}\n(★ the thesis files' λ 0.98, σ 100)", fontsize=9)
        ax.legend(handles=[Patch(color=cols[1], label="confirmed"), Patch(color=cols[0], label="NOT confirmed"),
                           Patch(color=cols[-1], label="no verdict")], fontsize=7, loc="upper left",
                  bbox_to_anchor=(1.01, 1.0))
        fig.tight_layout()
        p = Path(outdir) / f"claim_map_{key}.png"
        fig.savefig(p, dpi=90)
        plt.close(fig)
        files.append(p)
    return files


def section(out: str | Path, plots: bool = True, plot_dir: str | Path | None = None) -> str:
    """The report's claim-map section (Markdown): per claim a sentence where it holds and its heatmap;
    or one line naming the extra when the sweep engine is not installed."""
    try:
        import pyarrow  # noqa: F401
        rows, lams, sigmas = load(out)
    except ImportError:
        return "(the claim map needs the sweep engine: pip install 'ijc_rt[sweep]')"
    cm = claim_map(rows, lams, sigmas)
    pics = heatmaps(cm, lams, sigmas, plot_dir or out) if plots else []
    lines = [md_table([[k, d["claim"], region(d["codes"], lams, sigmas)] for k, d in cm.items()],
                      ["claim", "the source says", "where it holds (λ; σ)"]), ""]
    lines += [f"Not mapped: {k} ({why})." for k, why in NOT_MAPPED.items()] + [""]
    lines += [f"![{p.stem}]({p.name})" for p in pics]
    return "\n".join(lines) + "\n"
