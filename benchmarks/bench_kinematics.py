"""FK + capsules throughput for 10,000 random configurations (target >= 200,000 configs/s
on one core), and the CoM Jacobian for comparison."""
from __future__ import annotations

import common  # noqa: F401  (pins one thread before numpy loads)
import numpy as np

from humo import kinematics as kin
from humo import model as model_mod
from humo.model.kinematics import capsules_soa, pose_soa

N = 10_000


def main() -> None:
    m = model_mod.load()
    rng = np.random.default_rng(0)
    Q = rng.uniform(np.maximum(m.lower, -2), np.minimum(m.upper, 2), size=(N, 38))

    def fk_caps():
        pose = pose_soa(m, Q)
        capsules_soa(m, pose)

    t_soa = common.best_of(fk_caps)
    t_api = common.best_of(lambda: (kin.fk(m, Q), kin.capsules(m, Q)))
    t_caps = common.best_of(lambda: kin.capsules(m, Q))
    t_jc = common.best_of(lambda: kin.com_jacobian(m, Q[:1000]))
    rows = [
        ("fk + capsules, batch-last arrays (what collision uses)", f"{N / t_soa:,.0f} configs/s", ">= 200,000", "yes" if N / t_soa >= 2e5 else "NO"),
        ("capsules(Q) public API, (N, C, 3) out", f"{N / t_caps:,.0f} configs/s", ">= 200,000", "yes" if N / t_caps >= 2e5 else "NO"),
        ("fk(Q) + capsules(Q) as two public calls", f"{N / t_api:,.0f} configs/s", "-", "-"),
        ("com_jacobian, 1,000 configs", f"{1000 / t_jc:,.0f} configs/s", "-", "-"),
    ]
    common.table("kinematics: 10,000 configurations", rows)


if __name__ == "__main__":
    main()
