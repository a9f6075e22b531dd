"""Forward kinematics: batched closed form, the quaternion formulation, and the Jacobian.

Target (issue 2): 1000 configurations of a 3-link chain in well under a
millisecond (plain numpy reaches about 0.1 ms on this machine). The peer is
ikpy's forward kinematics of one configuration at a time, when it is installed.
"""

from __future__ import annotations

import numpy as np
from _harness import Table, median, timeit

from pfik import Chain
from pfik.quaternion import forward_kinematics


def main(quick: bool = False) -> None:
    table = Table("kinematics", "Forward kinematics (median seconds per batch)", quick=quick)
    repeat = 5 if quick else 50
    rng = np.random.default_rng(0)
    for lengths in ([1.0, 0.8, 0.6], [0.3] * 10):
        arm = Chain(lengths)
        n = arm.n_links
        for size in (1, 1000):
            theta = rng.uniform(-np.pi, np.pi, (size, n))
            ee = median(timeit(lambda: arm.end_effector(theta), repeat=repeat, number=20))
            joints = median(timeit(lambda: arm.joint_positions(theta), repeat=repeat, number=20))
            quat = median(timeit(lambda: forward_kinematics(arm, theta), repeat=repeat, number=5))
            jac = median(timeit(lambda: arm.jacobian(theta), repeat=repeat, number=20))
            row = dict(links=n, batch=size, end_effector_ms=ee * 1e3, joints_ms=joints * 1e3,
                       quaternion_ms=quat * 1e3, jacobian_ms=jac * 1e3)
            if n == 3 and size == 1000:
                row["target"] = "end_effector << 1 ms (numpy ref 0.1 ms)"
            table.add(**row)
        try:
            import ikpy.chain
            import ikpy.link
        except ImportError:
            table.notes.append("ikpy not installed: its forward kinematics was not measured")
        else:
            links = [ikpy.link.OriginLink()] + [
                ikpy.link.URDFLink(name=f"j{i}", origin_translation=[lengths[i - 1] if i else 0, 0, 0],
                                   origin_orientation=[0, 0, 0], rotation=[0, 0, 1])
                for i in range(n)
            ] + [ikpy.link.URDFLink(name="tip", origin_translation=[lengths[-1], 0, 0], joint_type="fixed",
                                    origin_orientation=[0, 0, 0])]
            ik_chain = ikpy.chain.Chain(links, active_links_mask=[False] + [True] * n + [False])
            thetas = rng.uniform(-np.pi, np.pi, (100, n))
            t = median(timeit(lambda: [ik_chain.forward_kinematics([0, *q, 0]) for q in thetas],
                              repeat=max(3, repeat // 10)))
            table.add(links=n, batch=1000, peer="ikpy (loop, scaled from 100)",
                      end_effector_ms=t * 10 * 1e3)
    table.write()


if __name__ == "__main__":
    main()
