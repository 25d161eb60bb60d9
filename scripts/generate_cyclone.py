#!/usr/bin/env python
"""Generate the example cyclone campaign raw_data/cyclone/ (thesis Table 4-1 test matrix).

Mean extent per pass from the cyclone correlation with the Table 6-4 constants (c_cyc = 1.67e-6 kg s/m²,
b_cyc = 4.95e-5, αH/K_c² = 2.69e-5 m²/J; exponents u³ d_p⁻¹ μ^−0.2 of Eq 4-3), a linear decline over 20
passes, handling losses, filter gain, and masses rounded to the 1e-4 g balance; the 12 m/s tests at the balance
resolution as the thesis observed. Fixed seed, so reruns give the same numbers. See labreduce.kinds.cyclone.kind.
synthetic_campaign for the model.

    python scripts/generate_cyclone.py [--out raw_data/cyclone] [--seed 4] [--model line|power]
                                       [--c-cyc 1.67e-6] [--b-cyc 4.95e-5]

--b-cyc 0 generates a campaign from the line through the origin (the nested model of the unification line's
intercept test; benchmarks/cyclone_unification.py draws such campaigns in memory).
"""
import argparse
from pathlib import Path

from labreduce.kinds.cyclone.kind import write_synthetic_campaign


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "raw_data" / "cyclone"))
    p.add_argument("--seed", type=int, default=4)
    p.add_argument("--model", choices=("line", "power"), default="line")
    p.add_argument("--c-cyc", type=float, default=1.67e-6, help="slope of the generating line [kg s/m²] (Table 6-4)")
    p.add_argument("--b-cyc", type=float, default=4.95e-5, help="intercept magnitude of the generating line [-] "
                   "(Table 6-4; 0: the line through the origin)")
    a = p.parse_args()
    for f in write_synthetic_campaign(Path(a.out), seed=a.seed, model=a.model, c_cyc=a.c_cyc, b_cyc=a.b_cyc):
        print(f"wrote {f}")


if __name__ == "__main__":
    main()
