"""Plots of packing structure: density profiles along x, y, z (paper Fig. 2c-e)."""

from pathlib import Path

from particlebed.io.atomic import atomic_path
from particlebed.structure.analysis import StructureReport


def plot_profiles(report: StructureReport, path: str | Path, label: str = "") -> Path:
    """Three panels of packing density against position / D."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = report.mean_diameter_m
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4), sharey=True)
    for ax, key in zip(axes, ("x", "y", "z"), strict=True):
        pos, phi = report.profiles[key]
        ax.plot(pos / d, phi, lw=0.9)
        ax.axhline(
            report.bulk_packing_density,
            color="C3",
            ls="--",
            lw=0.8,
            label=f"bulk {report.bulk_packing_density:.3f}",
        )
        ax.set_xlabel(f"{key} / D")
        ax.set_ylim(0, 1.0)
    axes[0].set_ylabel("packing density")
    axes[0].legend(fontsize=8)
    fig.suptitle(label or f"density profiles, D = {d * 1e6:.0f} um", fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return Path(path)
