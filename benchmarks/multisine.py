"""The road multisine of ``physics.road.time_domain_rms`` (the suite's
independent time-domain check of the road RMS): ``road.multisine``'s inverse
FFT against summing every component at every sample, as it was summed
before (in chunks of 200 components), side by side.

    python benchmarks/multisine.py [--repeat 3]

Class C at 20 m/s, the defaults of ``time_domain_rms`` (40 s recorded after
10 s settling, 1200 samples a second). Prints each method's median time and
their largest difference.
"""

from __future__ import annotations

import _pinned  # noqa: F401 — first: BLAS pinned to one thread before NumPy is imported
import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from dampopt.physics.road import Road, multisine  # noqa: E402

RECORD_S, SETTLE_S, FS_HZ, SEED = 40.0, 10.0, 1200.0, 0


def direct(t: np.ndarray, f: np.ndarray, A: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """Σ A·sin(2π f t + φ) over every component at every sample."""
    xr = np.zeros_like(t)
    for k in range(0, len(f), 200):
        xr += (A[k:k + 200, None] * np.sin(2 * np.pi * f[k:k + 200, None] * t[None] + phase[k:k + 200, None])).sum(0)
    return xr


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    road = Road("C", 20.0)
    fft_s, sum_s = [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        sine = multisine(road, RECORD_S, SETTLE_S, FS_HZ, SEED)
        fft_s.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ref = direct(sine.t, sine.f_hz, sine.amplitude_m, sine.phase_rad)
        sum_s.append(time.perf_counter() - t0)
    print(f"{len(sine.f_hz)} components, {len(sine.t)} samples")
    print(f"inverse FFT (road.multisine) {1e3 * np.median(fft_s):8.1f} ms")
    print(f"direct sum                   {1e3 * np.median(sum_s):8.1f} ms")
    gap = np.abs(sine.xr - ref).max()
    print(f"largest difference {gap:.1e} m, {gap / np.abs(ref).max():.1e} "
          f"of the peak")


if __name__ == "__main__":
    main()
