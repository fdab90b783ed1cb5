"""Outputs of a study: tables, figures and a Markdown report (behind `run` and `reproduce`)."""

from pathlib import Path

import numpy as np

from particlebed.io.atomic import atomic_path

TORR = 101325.0 / 760.0

#: Paper Table 2 (experiment) and physics.md: measured bulk packing densities by diameter.
MEASURED_DENSITY = {330e-6: 0.57, 67e-6: 0.55, 23e-6: 0.43}
PAPER_DEM_DENSITY = {330e-6: 0.57, 67e-6: 0.55, 23e-6: 0.46}
PAPER_CN = {330e-6: 3.1, 67e-6: 3.5, 23e-6: 4.2}


def _lookup(table: dict, d: float):
    for k, v in table.items():
        if np.isclose(k, d, rtol=0.05):
            return v
    return None


def _fmt(v) -> str:
    return "-" if v is None else f"{v:.3f}"


def packing_table(structures: dict[float, dict]) -> str:
    """Markdown Table 2: packing density (DEM bulk, DEM whole bed, SC, measured, paper DEM) and
    coordination numbers, per diameter."""
    lines = [
        "| D (um) | DEM bulk | DEM bed | SC | measured (paper) | paper DEM | CN DEM | "
        "CN paper | CN SC |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for d in sorted(structures):
        s = structures[d]
        dem = s.get("dem", {})
        sc = s.get("sc", {})
        f = _fmt
        lines.append(
            f"| {d * 1e6:.3g} | {f(dem.get('packing_density'))} "
            f"| {f(dem.get('bed_packing_density'))}"
            f" | {f(sc.get('packing_density'))} | {f(_lookup(MEASURED_DENSITY, d))}"
            f" | {f(_lookup(PAPER_DEM_DENSITY, d))} | {f(dem.get('coordination_number'))}"
            f" | {f(_lookup(PAPER_CN, d))} | {sc.get('coordination_number', '-')} |"
        )
    return "\n".join(lines) + "\n"


def contribution_table(rows: list[dict], pressure_Pa: float = 101325.0) -> str:
    """Markdown table of k_s / k_g / k_r shares of k_eff at one pressure."""
    lines = [
        "| structure | D (um) | T0 (C) | k_eff (W/m K) | k_s % | k_g % | k_r % |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: (r["structure"], r["diameter_m"], r["temperature_K"])):
        if not np.isclose(r["pressure_Pa"], pressure_Pa, rtol=1e-6):
            continue
        k = r["k_eff_W_mK"]
        lines.append(
            f"| {r['structure']} | {r['diameter_m'] * 1e6:.3g} | "
            f"{r['temperature_K'] - 273.15:.0f} | "
            f"{k:.4f} | {100 * r['k_s_W_mK'] / k:.1f} | {100 * r['k_g_W_mK'] / k:.1f} | "
            f"{100 * r['k_r_W_mK'] / k:.1f} |"
        )
    return "\n".join(lines) + "\n"


def write_report(
    out_dir: str | Path,
    rows: list[dict],
    structures: dict,
    figures: list[str],
    notes: list[str],
    timings: dict,
    deviations: list[dict] | None = None,
) -> Path:
    """``report.md`` with the tables and the figures."""
    out = Path(out_dir)
    parts = [
        "# particlebed study report\n",
        "## Packing (paper Table 2)\n",
        packing_table(structures),
        "\nBulk: at least 2 D from walls and below the free "
        "surface; bed: whole box below the free surface.\n",
        "## Contributions at 760 Torr (paper Fig. 6)\n",
        contribution_table(rows),
    ]
    if deviations:
        parts.append("\n## Deviation from measurements (paper Eq. 10)\n")
        parts.append(
            "| structure | D (um) | T0 (C) | P (Torr) | k_calc | k_exp | deviation % |\n"
            "|---|---|---|---|---|---|---|\n"
        )
        for r in deviations:
            parts.append(
                f"| {r['structure']} | {r['diameter_m'] * 1e6:.3g} | "
                f"{r['temperature_K'] - 273.15:.0f} | {r['pressure_Pa'] / TORR:.3g} | "
                f"{r['k_eff_W_mK']:.4f} | {r['k_exp_W_mK']:.4f} | "
                f"{100 * r['deviation']:.1f} |\n"
            )
    parts.append("\n## Figures\n")
    parts += [f"![{f}]({f})\n" for f in figures]
    parts.append("\n## Notes\n")
    parts += [f"- {n}\n" for n in notes]
    parts.append("\n## Timings (s)\n")
    parts += [f"- {k}: {v:.1f}\n" for k, v in timings.items()]
    with atomic_path(out / "report.md") as tmp:
        tmp.write_text("".join(parts))
    return out / "report.md"
