"""The thesis claim map (issue 20 item 5): the shipped sweep ``thesis_claim_map`` runs, its nominal
point reproduces the report's runs sample for sample (so its verdicts are the report's), and the
map's pinned regions."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyarrow", reason="the sweep extra (ijc_rt[sweep]) is installed by make test")

from ijc_rt.studies import claim_map as CM  # noqa: E402
from ijc_rt.studies import thesis_claims as TC  # noqa: E402
from ijc_rt.studies import thesis_runs as R  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::Warning")


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("claim_map")
    return CM.load(out)


def test_grid_is_the_stated_one(swept):
    rows, lams, sigmas = swept
    assert lams == [0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 1.0]
    assert sigmas == ["1e-4", "1e-2", "1", "100", "1e4", "1e6"]
    assert len(rows) == 4 + 4 * 3 * len(lams) * len(sigmas)           # fixed runs once per experiment
    assert {r["status"] for r in rows} == {"ok"}


def test_nominal_point_equals_the_report_runs(swept):
    rows, _, _ = swept
    src = CM.SweepRuns(rows, 0.98, "100")
    for exp in R.FILES:
        for v in R.CONTROLS:
            np.testing.assert_array_equal(src.errors(exp, v).e, R.errors(R.run(exp, v)).e, err_msg=f"{exp} {v}")
    cm = CM.claim_map(rows, [0.98], ["100"])
    base = {c.key: c for c in TC.all_claims()}
    assert set(cm) == set(base) - set(CM.NOT_MAPPED)
    for k, d in cm.items():
        assert d["codes"][0, 0] == CM.CODE[base[k].ok], k


#: the map's verdict grids (rows λ 0.5 .. 1, columns σ 1e-4 .. 1e6; 1 confirmed, 0 not, -1 no verdict), as
#: measured; a change of any cell fails here and must be reviewed (the runs are bit-reproducible)
PINNED_MAP = {
    "5.2-best": [[0, 1, 0, 1, 1, 0], [1, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0],
                 [0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]],
    "5.2-general": [[0] * 6] * 7,
    "5.4.1-learn": [[0] * 6, [0] * 6, [0, 0, 0, -1, 0, 0], [0] * 6, [0] * 6, [0] * 6, [-1, 0, 0, 0, 0, 0]],
    "5.5-order": [[0] * 6] * 6 + [[-1, 0, 0, 0, 0, 0]],
}


def test_pinned_regions(swept):
    rows, lams, sigmas = swept
    cm = CM.claim_map(rows, lams, sigmas)
    for k, grid in PINNED_MAP.items():
        assert cm[k]["codes"].tolist() == grid, k
    # the two findings of issue 20 the map must keep showing: σ = 1e-4 confirms 5.2-best at the files' λ,
    # and 5.4.1-disc holds over most of the grid (34 cells until session 4; the crude model's
    # (1 - e^-x)/x made accurate to an ulp flipped λ 0.8, σ 1e4 to "not confirmed": a cell of a
    # speckled region, docs/decisions.md "the crude model's (1 − e^{−x})/x")
    assert cm["5.2-best"]["codes"][lams.index(0.98), sigmas.index("1e-4")] == 1
    assert (cm["5.4.1-disc"]["codes"] == 1).sum() == 33
    assert cm["5.4.1-disc"]["codes"][lams.index(0.8), sigmas.index("1e4")] == 0
    # the counts docs/decisions.md quotes ("Thesis experiments: claims not confirmed")
    confirmed = {k: int((d["codes"] == 1).sum()) for k, d in cm.items()}
    assert {k: confirmed[k] for k in ("5.2-best", "5.4.2-best", "5.5-model3", "5.3-recovery", "5.2-general")} == \
        {"5.2-best": 5, "5.4.2-best": 10, "5.5-model3": 21, "5.3-recovery": 9, "5.2-general": 0}
    assert cm["5.3-recovery"]["codes"][lams.index(0.5)].tolist() == [1] * len(sigmas)
    assert np.all(cm["5.4.2-best"]["codes"][[lams.index(x) for x in (0.9, 0.95, 0.98, 1.0)]] != 1)


def test_region_sentence_and_heatmaps(swept, tmp_path):
    rows, lams, sigmas = swept
    codes = np.zeros((2, 3), int)
    assert CM.region(codes, [0.9, 1.0], ["a", "b", "c"]).startswith("confirmed nowhere")
    codes[1, 2] = 1
    codes[0, 0] = -1
    s = CM.region(codes, [0.9, 1.0], ["a", "b", "c"])
    assert s == "confirmed at 1 of 6 points: λ 1: σ c (no verdict at 1)"
    cm = CM.claim_map(rows, lams, sigmas)
    files = CM.heatmaps({k: cm[k] for k in ("5.2-best",)}, lams, sigmas, tmp_path)
    assert [f.name for f in files] == ["claim_map_5.2-best.png"] and files[0].stat().st_size > 1000
