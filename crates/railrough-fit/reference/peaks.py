"""Independent reference values for railrough-fit's peak tests (tests/p2_cano.rs).

Re-implements the paper's Eq. (2) transfer function (domain.md 4(a)-(c)) in numpy and finds
the peaks the Rust tests compare against:
  - the P2 peak of the displacement transfer |H/w^2| and of the acceleration transfer |H|;
  - the maximum of the analytic ABA spectrum |H|^2 S(f/v)/v with S ~ kappa^-3.
for the three vehicle/track sets of tests/common/mod.rs.

Run: python3 crates/railrough-fit/reference/peaks.py   (numpy and scipy; no random numbers)
"""
import numpy as np
import scipy
from scipy.optimize import minimize_scalar

SETS = {
    # name: (k_f, c_f, m_w, m_b, k1, c1, k_h, m_r, ei)
    "table1": (77e6, 32.8e3, 600.0, 1000.0, 1.40e6, 30e3, 1.35e9, 56.0, 4.86e6),
    "soft_ballast": (30e6, 150e3, 900.0, 1500.0, 1.2e6, 20e3, 1.4e9, 60.2, 6.42e6),
    "stiff_slab": (250e6, 40e3, 500.0, 800.0, 1.0e6, 15e3, 1.2e9, 54.8, 4.93e6),
}
SPEED = 20.0


def transfer(f, kf, cf, mw, mb, k1, c1, kh, mr, ei):
    w = 2 * np.pi * np.asarray(f, dtype=float)
    w2 = w * w
    s1 = k1 + 1j * w * c1
    hw = (s1 - mb * w2) / (-w2 * ((mw + mb) * s1 - mw * mb * w2))
    beta = np.sqrt(np.sqrt((kf - mr * w2 + 1j * w * cf) / (4 * ei)))  # principal root
    hr = 1 / (8 * ei * beta**3)
    return -w2 * hw / (hw + hr + 1 / kh)


def local_maxima(fun, lo, hi, n=20000):
    f = np.exp(np.linspace(np.log(lo), np.log(hi), n))
    y = fun(f)
    idx = np.where((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:]))[0] + 1
    out = []
    for i in idx:
        r = minimize_scalar(lambda x: -fun(x), bounds=(f[i - 1], f[i + 1]),
                            method="bounded", options={"xatol": 1e-10})
        out.append(r.x)
    return out


def main():
    print(f"numpy {np.__version__}, scipy {scipy.__version__}")
    for name, p in SETS.items():
        disp = lambda f: np.abs(transfer(f, *p)) / (2 * np.pi * np.asarray(f)) ** 2
        acc = lambda f: np.abs(transfer(f, *p))
        saa = lambda f: np.abs(transfer(f, *p)) ** 2 * (np.asarray(f) / SPEED) ** -3.0
        bounce = 2 * np.sqrt(p[4] / p[3]) / (2 * np.pi)
        print(name)
        print("  displacement-transfer maxima (Hz):", [round(float(x), 4) for x in local_maxima(disp, bounce, 1000)])
        print("  |H| maxima (Hz):", [round(float(x), 4) for x in local_maxima(acc, bounce, 1000)])
        print("  S_aa maxima, kappa^-3 roughness (Hz):", [round(float(x), 4) for x in local_maxima(saa, bounce, 1000)])


if __name__ == "__main__":
    main()
