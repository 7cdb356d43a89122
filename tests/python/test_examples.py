"""examples/python/train_tracking.py: the training loop must learn something measurable.

CEM over a linear policy on skyform/Tracking-v0 in an unmodelled constant wind (the PTSMC
without its estimator leaves a steady error): on 16 starts that training never saw, the
learned policy must beat the zero policy (the PTSMC alone) by at least 10 % in return and
cut the steady tracking error by at least 20 %. Measured with the example's defaults (all
seeded, 19 200 env steps): +22.6 % return, 0.0426 → 0.0249 m. On the plain helix without
wind it does not improve (−1.4 %; docs/python.md), which this test does not hide: it runs
both and requires the plain one to stay within 5 % of the zero policy either way.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def load_example():
    spec = importlib.util.spec_from_file_location("train_tracking", ROOT / "examples" / "python" / "train_tracking.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_training_improves_on_the_wind_task() -> None:
    out = load_example().train(verbose=False)
    gain = (out["learned_return"] - out["zero_return"]) / abs(out["zero_return"])
    assert gain >= 0.10, out
    assert out["learned_error"] <= 0.8 * out["zero_error"], out
    assert out["env_steps"] == 8 * 8 * 2 * 150


def test_training_on_the_plain_helix_is_reported_as_it_is() -> None:
    out = load_example().train(plain=True, verbose=False)
    gain = (out["learned_return"] - out["zero_return"]) / abs(out["zero_return"])
    # the PTSMC alone is already as good as this policy class gets here (measured −1.4 %)
    assert abs(gain) < 0.05, out
