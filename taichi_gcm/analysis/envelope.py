"""The strength envelope of finished runs, as a rock engineer reads it off a test series:
the peaks, the Mohr-Coulomb line (phi, c), the friction angle of each confinement interval
(a convex envelope shows as angles that grow with confinement, granite's is concave), the
Hoek-Brown curve of intact rock (sigma_ci, m_i) and, with a Brazilian run, sigma_t and q_u/sigma_t.

Runs are read from their result.json only (no re-analysis). They must share the settings that
make them one material (parameter set, assembly, layout, cracked contact); a run stopped by a
strain or step cap while still hardening has no peak and stays out of every fit (listed).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from taichi_gcm.errors import InputError
from taichi_gcm.labtests.measure import mohr_coulomb, secant_friction_angles
from taichi_gcm.rundir.reader import finished_runs, read_result

SAME = ("params", "layout", "cracked_contact")     # one material: these must agree (and the cylinders' assembly)
CONVEX_DEG = 3.0          # interval angles growing by more than this: a convex envelope (issue 17)


def run_dirs(paths) -> list[Path]:
    """Finished run directories among ``paths``: a run directory (it holds result.json) or a
    directory of runs (a `table2` or `study` output: every ``*/result.json`` in it)."""
    return finished_runs(paths)


def read_results(dirs) -> list[dict]:
    """The result.json of each run directory (``rundir.reader.read_result``: a lab-test result
    with a peak), with ``"_dir"`` its directory."""
    rows = []
    for d in dirs:
        res = read_result(d, keys=("peak_MPa",))
        res["_dir"] = str(d)
        rows.append(res)
    return rows


def hoek_brown(sigma3, sigma1) -> dict:
    """Hoek-Brown for intact rock, ``sigma_1 = sigma_3 + sigma_ci sqrt(m_i sigma_3 / sigma_ci + 1)``,
    fitted the way Hoek and Brown (1980) do: the line ``(sigma_1 - sigma_3)^2 = sigma_ci^2 +
    m_i sigma_ci sigma_3``. Returns dict(sigma_ci, m_i, r2) in the unit of the stresses (NaN
    where the line's intercept or slope is not positive: no Hoek-Brown curve fits)."""
    s3 = np.asarray(sigma3, float)
    y = (np.asarray(sigma1, float) - s3) ** 2
    if len(s3) < 2 or np.ptp(s3) == 0:
        return dict(sigma_ci=math.nan, m_i=math.nan, r2=math.nan)
    slope, intercept = np.polyfit(s3, y, 1)
    if intercept <= 0 or slope <= 0:
        return dict(sigma_ci=math.nan, m_i=math.nan, r2=math.nan)
    sci = math.sqrt(intercept)
    fit = intercept + slope * s3
    ss = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum((y - fit) ** 2)) / ss if ss > 0 else 1.0
    return dict(sigma_ci=sci, m_i=float(slope / sci), r2=r2)


def _kind(r):
    from taichi_gcm.labtests import lab_test
    return lab_test(r["test"])


def _check_same(rows) -> dict:
    cylinders = [r for r in rows if _kind(r).envelope]
    shared = {}
    for key, among in [(k, rows) for k in SAME] + [("assembly", cylinders)]:
        groups: dict[str, list[str]] = {}
        for r in among:
            groups.setdefault(str(r.get(key)), []).append(r["_dir"])
        if len(groups) > 1:
            which = "; ".join(f"{v!r} in {len(d)} run(s), e.g. {d[0]}" for v, d in groups.items())
            raise InputError(f"the runs are not one material and specimen: their {key} differ ({which})")
        shared[key] = among[0].get(key) if among else None
    shared["disc"] = next((r.get("assembly") for r in rows if not _kind(r).envelope), None)
    return shared


def envelope(rows: list[dict]) -> dict:
    """The envelope of ``rows`` (result.json dicts, ``read_results``): peaks, fits, and sigma_t."""
    from taichi_gcm.labtests import peak_reached
    if not rows:
        raise InputError("no runs given")
    shared = _check_same(rows)
    points, no_peak, brazilian = [], [], []
    for r in rows:
        kind = _kind(r)
        if not kind.envelope:                       # a tensile strength (the Brazilian)
            brazilian.append(r)
            continue
        s3 = float(r.get("confinement_MPa") or 0.0) if kind.membrane else 0.0
        point = dict(run=r["_dir"], test=r["test"], sigma3_MPa=s3, sigma1_MPa=float(r["peak_MPa"]),
                     strain_at_peak=r.get("strain_at_peak"), E_GPa=r.get("E_GPa"), nu=r.get("nu"),
                     status=r.get("status"))
        (points if peak_reached(r) else no_peak).append(point)
    points.sort(key=lambda p: p["sigma3_MPa"])
    s3 = [p["sigma3_MPa"] for p in points]
    s1 = [p["sigma1_MPa"] for p in points]
    out = dict(material=shared, points=points, no_peak=no_peak)
    if len(set(s3)) >= 2:
        mc = mohr_coulomb(s3, s1)
        out["mohr_coulomb"] = dict(phi_deg=mc["phi_deg"], c_MPa=mc["c"], q_MPa=mc["q"], N=mc["N"])
        out["intervals"] = [dict(sigma3_MPa=list(i["sigma3_MPa"]), phi_deg=i["phi_deg"])
                            for i in secant_friction_angles(s3, s1)]
        angles = [i["phi_deg"] for i in out["intervals"]]
        rise = max((b - a for a, b in zip(angles, angles[1:])), default=0.0)
        out["convex"] = bool(rise > CONVEX_DEG)
        out["largest_interval_rise_deg"] = float(rise)
        out["hoek_brown"] = hoek_brown(s3, s1)
    if brazilian:
        st = float(np.mean([b[_kind(b).strength_key] for b in brazilian]))
        out["sigma_t_MPa"] = st
        uni = [p["sigma1_MPa"] for p in points if p["sigma3_MPa"] == 0]
        if uni:
            out["qu_over_sigma_t"] = float(np.mean(uni)) / st
    return out


def _f(x, fmt):
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def format_markdown(env: dict) -> str:
    m = env["material"]
    lines = [f"{m['params']} on {m['assembly']} ({m['layout']}, cracked contact {m['cracked_contact']})", "",
             "| test | σ3 MPa | σ1 peak MPa | strain at peak | E GPa | ν | run |", "|---|---|---|---|---|---|---|"]
    for p in env["points"]:
        eps = p["strain_at_peak"]
        lines.append(f"| {p['test']} | {p['sigma3_MPa']:g} | {p['sigma1_MPa']:.1f} | "
                     f"{_f(None if eps is None else 100 * eps, '.2f')}% | {_f(p['E_GPa'], '.1f')} | "
                     f"{_f(p['nu'], '.3f')} | {p['run']} |")
    for p in env["no_peak"]:
        lines.append(f"| {p['test']} | {p['sigma3_MPa']:g} | no peak ({p['status']}; largest {p['sigma1_MPa']:.1f}) "
                     f"| | | | {p['run']} |")
    lines.append("")
    if "mohr_coulomb" in env:
        mc, hb = env["mohr_coulomb"], env["hoek_brown"]
        lines.append(f"Mohr-Coulomb: φ {mc['phi_deg']:.1f}°, c {mc['c_MPa']:.1f} MPa "
                     f"(σ1 = {mc['q_MPa']:.1f} + {mc['N']:.2f} σ3)")
        lines.append("Interval friction angles: " + ", ".join(
            f"{a:g}-{b:g} MPa {_f(i['phi_deg'], '.1f')}°" for i in env["intervals"] for a, b in [i["sigma3_MPa"]])
            + (f" (convex: an interval angle rises by {env['largest_interval_rise_deg']:.1f}°)" if env["convex"]
               else " (not convex)"))
        if math.isnan(hb["sigma_ci"]):
            lines.append("Hoek-Brown (intact): no curve fits ((σ1 - σ3)² against σ3 has no positive intercept "
                         "and slope)")
        else:
            lines.append(f"Hoek-Brown (intact): σci {hb['sigma_ci']:.1f} MPa, m_i {hb['m_i']:.1f}, R² {hb['r2']:.3f}")
    else:
        lines.append("No envelope: peaks at fewer than two confinements.")
    if "sigma_t_MPa" in env:
        ratio = env.get("qu_over_sigma_t")
        lines.append(f"Brazilian σt {env['sigma_t_MPa']:.2f} MPa" + (f", q_u/σt {ratio:.2f}" if ratio else ""))
    return "\n".join(lines) + "\n"
