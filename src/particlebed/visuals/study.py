"""Figures of the end-to-end study (paper Figs. 4-6)."""

from pathlib import Path

import numpy as np

from particlebed.io.atomic import atomic_path

TORR = 101325.0 / 760.0
STYLE = {"dem": "-", "sc": "--", "bcc": "-.", "fcc": ":"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    _plt().close(fig)
    return Path(path)


def _sel(rows, **kw):
    return [
        r
        for r in rows
        if all(
            np.isclose(r[k], v, rtol=1e-6) if isinstance(v, float) else r[k] == v
            for k, v in kw.items()
        )
    ]


def _k_eff_line(ax, x, rr, style: str, color: str, label: str) -> None:
    """k_eff of ``rr`` against ``x``, with the seeds' standard deviation (``k_eff_std_W_mK``,
    written by ``--seeds N``) as error bars where the rows have it."""
    yerr = [r["k_eff_std_W_mK"] for r in rr] if all("k_eff_std_W_mK" in r for r in rr) else None
    ax.errorbar(
        x,
        [r["k_eff_W_mK"] for r in rr],
        yerr=yerr,
        fmt=style,
        color=color,
        marker="o",
        ms=3,
        capsize=2 if yerr else 0,
        label=label,
    )


def plot_k_vs_temperature(rows: list[dict], path: str | Path, measurements=None) -> Path:
    """k_eff against T0, one panel per diameter, a colour per pressure (Fig. 4a-c)."""
    plt = _plt()
    sizes = sorted({r["diameter_m"] for r in rows})
    fig, axes = plt.subplots(1, len(sizes), figsize=(4.2 * len(sizes), 3.6), squeeze=False)
    for ax, d in zip(axes[0], sizes, strict=True):
        for ci, P in enumerate(sorted({r["pressure_Pa"] for r in rows}, reverse=True)):
            for s in sorted({r["structure"] for r in rows}):
                rr = sorted(
                    _sel(rows, diameter_m=d, pressure_Pa=P, structure=s),
                    key=lambda r: r["temperature_K"],
                )
                if not rr:
                    continue
                t = [r["temperature_K"] - 273.15 for r in rr]
                _k_eff_line(ax, t, rr, STYLE.get(s, "-"), f"C{ci}", f"{s} {P / TORR:.3g} Torr")
                if s == "dem" or len({r["structure"] for r in rows}) == 1:
                    ax.plot(t, [r["k_zbs_W_mK"] for r in rr], ":", color=f"C{ci}", lw=0.8)
            if measurements:
                mm = [
                    m
                    for m in measurements
                    if np.isclose(m["diameter_m"], d) and np.isclose(m["pressure_Pa"], P, rtol=1e-3)
                ]
                ax.plot(
                    [m["temperature_K"] - 273.15 for m in mm],
                    [m["k_W_mK"] for m in mm],
                    "s",
                    color=f"C{ci}",
                    mfc="none",
                )
        ax.set_title(f"D = {d * 1e6:.3g} um (dotted: ZBS)", fontsize=9)
        ax.set_xlabel("T0 (C)")
        ax.set_ylabel("k_eff (W/m K)")
        ax.legend(fontsize=6)
    fig.tight_layout()
    return _save(fig, path)


def plot_k_vs_pressure(rows: list[dict], path: str | Path, temperatures_K=None) -> Path:
    """k_eff against gas pressure at chosen temperatures, a colour per diameter (Fig. 4d-f)."""
    plt = _plt()
    temps = temperatures_K or sorted({r["temperature_K"] for r in rows})[:3]
    temps = [t for t in temps if _sel(rows, temperature_K=float(t))]
    fig, axes = plt.subplots(
        1, max(len(temps), 1), figsize=(4.2 * max(len(temps), 1), 3.6), squeeze=False
    )
    for ax, T in zip(axes[0], temps, strict=False):
        for ci, d in enumerate(sorted({r["diameter_m"] for r in rows})):
            for s in sorted({r["structure"] for r in rows}):
                rr = sorted(
                    _sel(rows, diameter_m=d, temperature_K=float(T), structure=s),
                    key=lambda r: r["pressure_Pa"],
                )
                if rr:
                    p_torr = [r["pressure_Pa"] / TORR for r in rr]
                    _k_eff_line(
                        ax, p_torr, rr, STYLE.get(s, "-"), f"C{ci}", f"{s} {d * 1e6:.3g} um"
                    )
        ax.set_xscale("log")
        ax.set_title(f"T0 = {T - 273.15:.0f} C", fontsize=9)
        ax.set_xlabel("N2 pressure (Torr)")
        ax.set_ylabel("k_eff (W/m K)")
        ax.legend(fontsize=6)
    fig.tight_layout()
    return _save(fig, path)


def plot_contributions(rows: list[dict], path: str | Path, pressure_Pa: float = 101325.0) -> Path:
    """Stacked shares of k_s, k_g, k_r in k_eff at one pressure, per size and structure
    (Fig. 6)."""
    plt = _plt()
    sizes = sorted({r["diameter_m"] for r in rows})
    fig, axes = plt.subplots(1, len(sizes), figsize=(4.2 * len(sizes), 3.6), squeeze=False)
    for ax, d in zip(axes[0], sizes, strict=True):
        rr = sorted(
            _sel(rows, diameter_m=d, pressure_Pa=pressure_Pa),
            key=lambda r: (r["structure"], r["temperature_K"]),
        )
        labels = [f"{r['structure']} {r['temperature_K'] - 273.15:.0f} C" for r in rr]
        x = np.arange(len(rr))
        bottom = np.zeros(len(rr))
        for key, name in (("k_s_W_mK", "k_s"), ("k_g_W_mK", "k_g"), ("k_r_W_mK", "k_r")):
            share = np.array([100 * r[key] / r["k_eff_W_mK"] for r in rr])
            ax.bar(x, share, bottom=bottom, label=name)
            bottom += share
        ax.set_xticks(x, labels, fontsize=6, rotation=90)
        ax.set_ylabel(f"share of k_eff at {pressure_Pa / TORR:.3g} Torr (%)")
        ax.set_title(f"D = {d * 1e6:.3g} um", fontsize=9)
        ax.set_ylim(0, 118)  # room for the legend above the bars
        ax.legend(fontsize=7, ncol=3, loc="upper center")
    fig.tight_layout()
    return _save(fig, path)


def plot_deviation(dev: list[dict], path: str | Path) -> Path:
    """Relative deviation from measurements (paper Eq. 10, Fig. 5)."""
    plt = _plt()
    sizes = sorted({r["diameter_m"] for r in dev}) or [0.0]
    fig, axes = plt.subplots(1, len(sizes), figsize=(4.2 * len(sizes), 3.4), squeeze=False)
    for ax, d in zip(axes[0], sizes, strict=True):
        rr = [r for r in dev if np.isclose(r["diameter_m"], d)]
        for k, s in enumerate(sorted({r["structure"] for r in rr})):
            pts = [r for r in rr if r["structure"] == s]
            ax.plot(
                [r["temperature_K"] - 273.15 + 4 * k for r in pts],
                [100 * r["deviation"] for r in pts],
                "o" if s == "dem" else "s",
                label=s,
            )
        ax.set_xlabel("T0 (C)")
        ax.set_ylabel("deviation from measurement (%)")
        ax.set_title(f"D = {d * 1e6:.3g} um", fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)
