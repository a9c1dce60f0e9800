"""Low-pass results of troupe-metrics under the numpy build it runs on, for the portability fixture.

NOT part of the tests: run it once per numpy build, each in its own virtual environment with
troupe-metrics importable, and merge the outputs into ``lowpass.json`` (see README.md here):

    python make_lowpass.py dataset.npz OUT.json
"""

from __future__ import annotations

import json
import sys

import numpy as np
import scipy
from scipy import signal

from troupe_metrics import Curve
from troupe_metrics import reliability as rel

EVAL_POINTS = [50_000 + 100_000 * k for k in range(20)]


def main() -> None:
    data = np.load(sys.argv[1])
    steps, values = data["steps"], data["values"]
    out = {"numpy": np.__version__, "scipy": scipy.__version__, "sos": {}, "transfer_function": {}, "curves": {}}
    b, a = signal.butter(8, 0.01)
    for i in range(values.shape[0]):
        for t in range(values.shape[1]):
            curves = [Curve(steps, v) for v in values[i, t]]
            key = f"{i}/{t}"
            out["sos"][key] = {
                "IqrAcrossRuns": rel.dispersion_across_runs(curves, EVAL_POINTS, 100_000, 0.01, "curve_range").tolist(),
                "LowerCVaROnAcross": rel.risk_across_runs(
                    curves, 0.05, EVAL_POINTS, 100_000, 0.01, "curve_range"
                ).tolist(),
            }
            # the reference's transfer-function filter, for the note on its build-to-build spread
            filtered = [Curve(steps, signal.filtfilt(b, a, v, padlen=27)) for v in values[i, t]]
            dr = rel.dispersion_across_runs(filtered, EVAL_POINTS, 100_000, None) / np.median(
                [rel.curve_range(c) for c in curves]
            )  # the baseline is the unfiltered curves' range, as the reference
            out["transfer_function"][key] = dr.tolist()
    for i, t, r in ((0, 0, 0), (1, 2, 3), (2, 1, 4)):
        out["curves"][f"{i}/{t}/{r}"] = rel.lowpass_filter(Curve(steps, values[i, t, r]), 0.01).values.tolist()
    with open(sys.argv[2], "w") as fh:
        json.dump(out, fh)


if __name__ == "__main__":
    main()
