"""The record of a lab-test kind, and the compression tests' measurements (SPEC §5)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from taichi_gcm.labtests.measure import area_corrected_stress, elastic_constants


@dataclass(frozen=True)
class LabTest:
    """One kind of laboratory test.

    name            : the name users type (``taichi-gcm run NAME``) and result.json's ``test``
    specimen        : assembly shape it needs, ``"cylinder"`` (axis z) or ``"disc"`` (axis y)
    rate            : the paper's platen speed, m per quasi-static step (section 3)
    default_rate_multiple, default_rate_control : how a test runs unless told (issue 15):
                      the platen at this multiple of the paper's speed, "fixed" or "adaptive"
                      (loading.RATE_CONTROLS); each the fast path measured inside issue 15's
                      error bounds against the paper's rate on the paper's specimens
                      (docs/performance.md, "Time to answer: the defaults")
    max_strain      : default stop at this axial strain (Brazilian: platen displacement / D)
    membrane        : servo-controlled membrane panels around the specimen, an isotropic
                      stage before loading, and a confinement that may be > 0
    assembly_prefix : the named assembly of a size is ``prefix + size`` (``brazilian-coarse``)
    strength_key    : result.json's strength field (renderer titles, the campaign's tables)
    strength_label  : its name in titles
    curve           : history.csv column of the loading curve (peak step, plots)
    curve_label     : its axis label
    plot            : the renderer's loading plot, ``"stress_strain"`` (with lateral and
                      volumetric strain) or ``"load_displacement"``
    envelope        : its peak is a point (sigma_3, sigma_1) of the strength envelope
    gauges          : strain gauges on the specimen (``measure.gauge_sets``: end slabs and a
                      mid-height ring of a cylinder): history.csv's gauge columns and the
                      result's E_gauge_GPa, nu_gauge
    """

    name: str
    specimen: str
    rate: float
    max_strain: float
    default_rate_multiple: float = 1.0
    default_rate_control: str = "fixed"
    membrane: bool = False
    assembly_prefix: str = ""
    strength_key: str = "peak_MPa"
    strength_label: str = "peak"
    curve: str = "axial_stress_MPa"
    curve_label: str = "axial stress [MPa]"
    plot: str = "stress_strain"
    envelope: bool = True
    gauges: bool = True

    @property
    def default_rate(self) -> float:
        """The platen speed a test runs at unless told [m per step]."""
        return self.rate * self.default_rate_multiple

    def assembly_for(self, size: str) -> str:
        """The named assembly of this test at a size (``coarse``, ``fine``, ``small``...)."""
        return self.assembly_prefix + size

    def measure(self, disp: float, load: float, gap0: float, geometry: Mapping,
                lateral: Callable[[], float]) -> tuple[float, float, float]:
        """(axial strain, axial stress [Pa], lateral strain) of one record, compression
        positive: platen displacement over the initial gap, platen load over the section."""
        area = math.pi * (0.5 * geometry["diameter"]) ** 2
        return disp / gap0, load / area, lateral()

    def corrected_stress(self, load: float, geometry: Mapping, lateral: float) -> float:
        """Axial stress of one record on the current section [Pa]: the platen load over
        pi (R (1 - lateral))^2 (``measure.area_corrected_stress``), lateral compression positive."""
        return area_corrected_stress(load, 0.5 * geometry["diameter"], lateral)

    def results(self, strain: np.ndarray, stress: np.ndarray, lateral: np.ndarray, load_N: np.ndarray,
                confinement: float, columns: Mapping | None = None) -> dict:
        """The fields this test adds to result.json from its loading curve (SI arrays).

        Compression: E, nu (tangent over 40-60% of the peak deviator) and the secant
        modulus at 50% (``measure.elastic_constants``), and the deviator at the peak. With
        the run's history ``columns`` (history.csv's, by name), also E_gauge_GPa, nu_gauge
        (the same fit on the gauge strains, same window) and the peak of the area-corrected
        stress and its deviator."""
        ipk = int(np.argmax(stress))
        deviator = stress - confinement
        E, nu, E_sec = elastic_constants(strain, deviator, lateral)
        out = dict(E_GPa=E / 1e9, nu=nu, E_secant_GPa=E_sec / 1e9, deviator_peak_MPa=float(deviator[ipk] / 1e6))
        if columns is None:
            return out
        if self.gauges and "gauge_axial_strain" in columns:
            E_g, nu_g, _ = elastic_constants(columns["gauge_axial_strain"], deviator, columns["gauge_lateral_strain"])
            out.update(E_gauge_GPa=E_g / 1e9, nu_gauge=nu_g)
        if "axial_stress_corrected_MPa" in columns and len(columns["axial_stress_corrected_MPa"]):
            corrected = np.asarray(columns["axial_stress_corrected_MPa"], float)
            icp = int(np.argmax(corrected))
            out.update(peak_corrected_MPa=float(corrected[icp]),
                       deviator_peak_corrected_MPa=float(corrected[icp] - confinement / 1e6))
        return out
