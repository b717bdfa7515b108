"""Figures of a ModalResult: mode shape and energy shares per mode (private)."""

from __future__ import annotations

import textwrap

import numpy as np


def plot_modes(res, ax=None, modes=None):
    import matplotlib.pyplot as plt

    if modes is None:
        modes = list(res.elastic[:4]) or [0]
    modes = [int(m) for m in modes]
    n = len(modes)
    if ax is None:
        fig, axes = plt.subplots(n, 2, figsize=(12, 3.3 * n + 0.6), squeeze=False,
                                 gridspec_kw={"width_ratios": [1.1, 1.0]})
    else:
        axes = np.asarray(ax).reshape(n, 2)
        fig = axes[0, 0].figure
    x = np.arange(len(res.dofs))
    referred = res.kinematic_factors is not None and not np.all(res.kinematic_factors == 1)
    for row, m in enumerate(modes):
        a_shape, a_energy = axes[row]
        phi = res.referred_shapes[:, m]
        scale = np.max(np.abs(phi)) or 1.0
        a_shape.bar(x, phi / scale, color=["C0" if "rotation" in d else "C2" for d in res.dofs])
        a_shape.axhline(0, color="k", lw=0.6)
        a_shape.set_xticks(x)
        a_shape.set_xticklabels(res.dofs, rotation=60, ha="right", fontsize=7)
        a_shape.set_ylabel("shape, referred (-)" if referred else "normalised shape (-)")
        a_shape.set_xlabel("degree of freedom (rad or m)", fontsize=8)
        a_shape.set_ylim(-1.15, 1.15)
        f = res.frequency_hz[m]
        if res.rigid[m]:
            title = f"mode {m + 1}: rigid body (0 Hz)"
        else:
            title = f"mode {m + 1}: {f:.4g} Hz, damping {100 * res.damping_ratio[m]:.2g} %"
        a_shape.set_title(title, fontsize=9, loc="left")
        # energy bars: kinetic per component, strain per spring (parts above 1 %)
        ke = 100 * res.kinetic_energy_share[m]
        se = 100 * np.nan_to_num(res.strain_energy_share[m])
        kc = [(c, v) for c, v in zip(res.components, ke) if v >= 1.0]
        sc = [(s, v) for s, v in zip(res.springs, se) if v >= 1.0]
        names = [f"KE {c}" for c, _ in kc] + [f"SE {s}" for s, _ in sc]
        vals = [v for _, v in kc] + [v for _, v in sc]
        colors = ["C1"] * len(kc) + ["C4"] * len(sc)
        y = np.arange(len(names))
        a_energy.barh(y, vals, color=colors)
        a_energy.set_yticks(y)
        a_energy.set_yticklabels(names, fontsize=7)
        a_energy.invert_yaxis()
        a_energy.set_xlim(0, 115)
        a_energy.set_xlabel("share of modal energy (%)")
        for yi, v in zip(y, vals):
            a_energy.text(v + 1.5, yi, f"{v:.0f}", va="center", fontsize=7)
        a_energy.set_title("\n".join(textwrap.wrap(res.labels[m], 70)), fontsize=8, loc="left")
    from matplotlib.patches import Patch

    ref = res.dofs[0].split(".")[0]
    fig.legend(handles=[Patch(color="C0", label=f"rotation DOF (referred to the {ref} shaft "
                                                "by the speed ratios)" if referred
                              else "rotation DOF"),
                        Patch(color="C2", label="translation DOF"),
                        Patch(color="C1", label="kinetic energy (KE) per component"),
                        Patch(color="C4", label="strain energy (SE) per spring")],
               loc="upper center", ncol=4, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.5 / (3.3 * n + 0.6)))
    return fig
